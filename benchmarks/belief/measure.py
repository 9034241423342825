"""The shipped belief on the paper grid's and the mild grid's dynamics halves (#20, docs/belief.md).

    python benchmarks/belief/measure.py --out benchmarks/results/belief/walker2d
    python benchmarks/belief/measure.py --belief RUN_DIR --episodes 4 --out /tmp/bm

For each agent (``--agents``, greedy as in evaluate), each dynamics half (``--dynamics``: the
conf/dynamics/ options, plus ``mass1_7`` — in the prior's support, on no grid — and ``mass2_5``
— outside it) and each condition — C3 (the dynamics half alone) and C4 with each mask of
conf/observation/ (``--observations``) — ``--episodes`` paired episodes (reset seeds 10000 + e,
onset 50, the combined stressor's) are stepped in one lockstep batch with the belief
(``epistrap.belief.Belief``) reading only o_t and a_{t−1}. Per configuration:

- ``acc50``: P(most probable dynamics kind = the true one) at row onset + 50, over the episodes
  still running there (``n50``);
- ``tti_median`` / ``identified``: median time-to-identify (``epistrap.belief.time_to_identify``,
  over the episodes that identify) and the fraction that do;
- ``gap_0_50`` / ``gap_200_end``: ``epistrap.belief.epistemic_gap`` (the probe's units: the range
  of θ over the configuration's rows) averaged over rows 0–49 and ≥ 200 steps after onset;
- ``coverage90``: ``credible_coverage`` at level 0.9 over post-onset rows;
- ``obs_acc5`` / ``mask_exact5``: observation kind right, and every dim's P(hidden) on the right
  side of 1/2, 5 steps after onset (C4);
- ``return``, ``length``: the episodes' mean return and length.

Writes ``OUT/metrics.csv`` and ``OUT/summary.md`` (this command line at the top).
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from epistrap.api import (
    Belief,
    compose_config,
    credible_coverage,
    theta_mean,
    theta_vector,
    time_to_identify,
)

ONSET = 50
DYNAMICS = [
    "delay1",
    "delay2",
    "delay3",
    "mass1_5",
    "mass2_0",
    "gear0_6",
    "mass1_2",
    "gear0_8",
    "friction0_5",
    "mass1_7",
    "mass2_5",
]
OBSERVATIONS = ["mask1", "mask2", "mask3", "mask4", "mask6"]
EXTRA = {"mass1_7": ("mass1_5", 1.7), "mass2_5": ("mass1_5", 2.5)}


def stressor(dyn: str, obs: str | None):
    """(stressor config, condition) from the conf groups (extras: mass1_5 with another scale)."""
    base, scale = EXTRA.get(dyn, (dyn, None))
    ov = ["+stressor=combined", f"+dynamics={base}", f"stressor.onset={ONSET}"]
    ov += [f"+observation={obs}"] if obs else []
    ov += [f"stressor.dynamics.0.scale={scale}"] if scale else []
    cfg = compose_config("evaluate", ov)
    return cfg, ("C4" if obs else "C3")


def build(dynamics, observations, episodes):
    """Envs of every configuration x episode, with their labels."""
    from epistrap.api import make_env

    envs, labels = [], []
    for dyn in dynamics:
        for obs in [None, *observations]:
            cfg, cond = stressor(dyn, obs)
            for e in range(episodes):
                envs.append(make_env(cfg.env, cfg.stressor, cond))
                labels.append(
                    {"dynamics": dyn, "observation": obs or "none", "condition": cond, "episode": e}
                )
    return envs, labels, cfg.env


def step_rows(belief: Belief, post, privileged: list, first: bool) -> dict[str, np.ndarray]:
    """What one step contributes per env: predicted / true kind, E_q[θ] and θ, 90 % coverage,
    observation kind and hidden dims right."""
    from epistrap.api import kind_index, observation_targets

    spec = belief.spec
    theta = np.stack([theta_vector({} if first else p.get("theta", {}), spec) for p in privileged])
    obs_t = [observation_targets(p, spec) for p in privileged]
    hidden = np.stack([h for _, h in obs_t])
    return {
        "kind": np.argmax(post.p_kind, 1),
        "true_kind": kind_index(theta, spec),
        "theta_mean": theta_mean(post),
        "theta": theta,
        "coverage": credible_coverage(post, theta, 0.9),
        "obs_ok": np.argmax(post.p_obs_kind, 1) == np.array([k for k, _ in obs_t]),
        "hidden_ok": ((post.p_hidden > 0.5) == hidden).all(1),
    }


def rollout(agent: str, belief: Belief, envs, seeds, max_t: int = 1000):
    """Lockstep greedy episodes; per step the rows of :func:`step_rows` and which envs had a
    row (``valid [T, N]``), and each env's return and length."""
    from epistrap.api import load_policy, resolve_checkpoint

    n, spec = len(envs), belief.spec
    runner = load_policy(resolve_checkpoint(agent)[0], spec.obs_dim).runner(n)
    first = [env.reset(seed=int(s)) for env, s in zip(envs, seeds, strict=True)]
    obs = np.stack([o for o, _ in first])
    priv = [info["privileged"] for _, info in first]
    belief.reset(n)
    prev = np.zeros((n, spec.act_dim), dtype=np.float32)
    has_row, running = np.ones(n, dtype=bool), np.ones(n, dtype=bool)
    ret, length, steps = np.zeros(n), np.zeros(n, dtype=int), []
    for t in range(max_t + 1):
        post = belief.step(obs, prev)
        steps.append({**step_rows(belief, post, priv, t == 0), "valid": has_row.copy()})
        if not running.any():
            break
        act = runner.act(obs)
        has_row = running.copy()
        for i in np.flatnonzero(running):
            o, r, term, trunc, info = envs[i].step(act[i])
            obs[i], priv[i] = o, info["privileged"]
            ret[i], length[i] = ret[i] + r, length[i] + 1
            running[i] = not (term or trunc)
        prev = act
    rows = {k: np.stack([s[k] for s in steps]) for k in steps[0]}
    return rows, ret, length


def _window_gap(rows, cols, ranges, lo, hi) -> float:
    """Mean epistemic gap of the rows lo <= t − onset < hi of the envs ``cols``."""
    T = rows["valid"].shape[0]
    t = np.arange(T)[:, None] - ONSET
    m = rows["valid"][:, cols] & (t >= lo) & (t < hi)
    if not m.any():
        return float("nan")
    keep = ranges > 1e-12
    err = (rows["theta_mean"][:, cols][m][:, keep] - rows["theta"][:, cols][m][:, keep]) / ranges[
        keep
    ]
    return float((err**2).mean(1).mean())


def _tti(rows, names, col: int) -> float:
    valid = rows["valid"][:, col]
    kinds = np.asarray(names, dtype=object)[rows["kind"][valid, col]]
    true = rows["true_kind"][valid, col]
    if len(true) <= ONSET + 1:
        return float("nan")
    return time_to_identify(kinds, names[int(true[-1])], ONSET, names)


def config_metrics(rows, names, cols: np.ndarray, ret, length) -> dict:
    """The module docstring's metrics for the envs ``cols`` of one configuration."""
    valid = rows["valid"][:, cols]
    th = rows["theta"][:, cols][valid]
    ranges = th.max(0) - th.min(0)
    at = ONSET + 50
    n50 = valid[at] if at < len(valid) else np.zeros(len(cols), bool)
    right = rows["kind"][at, cols] == rows["true_kind"][at, cols] if n50.any() else n50
    tti = np.array([_tti(rows, names, c) for c in cols])
    post = valid & (np.arange(len(valid))[:, None] > ONSET)
    a5 = ONSET + 5
    v5 = valid[a5] if a5 < len(valid) else np.zeros(len(cols), bool)
    return {
        "episodes": len(cols),
        "return": float(ret[cols].mean()),
        "length": float(length[cols].mean()),
        "n50": int(n50.sum()),
        "acc50": float(right[n50].mean()) if n50.any() else float("nan"),
        "identified": float(np.isfinite(tti).mean()),
        "tti_median": float(np.nanmedian(tti)) if np.isfinite(tti).any() else float("nan"),
        "gap_0_50": _window_gap(rows, cols, ranges, 0, 50),
        "gap_200_end": _window_gap(rows, cols, ranges, 200, 10_000),
        "rows_200_end": int((valid & (np.arange(len(valid))[:, None] >= ONSET + 200)).sum()),
        "coverage90": float(rows["coverage"][:, cols][post].mean()) if post.any() else np.nan,
        "obs_acc5": float(rows["obs_ok"][a5, cols][v5].mean()) if v5.any() else np.nan,
        "mask_exact5": float(rows["hidden_ok"][a5, cols][v5].mean()) if v5.any() else np.nan,
    }


def measure(args) -> pd.DataFrame:
    belief = Belief.load(args.belief, obs_dim=17, env_id="Walker2d-v5")
    names = belief.spec.dyn_kinds
    out = []
    for agent in args.agents:
        t0 = time.time()
        envs, labels, _ = build(args.dynamics, args.observations, args.episodes)
        seeds = [10_000 + lab["episode"] for lab in labels]
        rows, ret, length = rollout(agent, belief, envs, seeds)
        lab = pd.DataFrame(labels)
        for (dyn, obs), g in lab.groupby(["dynamics", "observation"], sort=False):
            m = config_metrics(rows, names, g.index.to_numpy(), ret, length)
            out.append(
                {
                    "agent": agent,
                    "dynamics": dyn,
                    "observation": obs,
                    "condition": g.condition.iloc[0],
                    **m,
                }
            )
        print(f"{agent}: {len(envs)} episodes in {time.time() - t0:.0f} s", flush=True)
    return pd.DataFrame(out)


def md_table(df: pd.DataFrame) -> str:
    def cell(v):
        if isinstance(v, float):
            return "—" if np.isnan(v) else f"{v:.3g}" if abs(v) < 1000 else f"{v:.0f}"
        return str(v)

    head = "| " + " | ".join(df.columns) + " |\n|" + "|".join("---" for _ in df.columns) + "|"
    return "\n".join([head, *("| " + " | ".join(cell(v) for v in r) + " |" for r in df.values)])


def summary_md(df: pd.DataFrame, command: str) -> str:
    """The C3 rows, and C4 averaged over the masks, per agent and dynamics half."""
    cols = ["acc50", "identified", "tti_median", "gap_0_50", "gap_200_end", "coverage90"]
    c3 = df[df.condition == "C3"][["agent", "dynamics", "length", "n50", *cols]]
    c4 = (
        df[df.condition == "C4"]
        .groupby(["agent", "dynamics"], sort=False)[
            ["length", "n50", *cols, "obs_acc5", "mask_exact5"]
        ]
        .mean()
        .reset_index()
    )
    return (
        f"# Belief on the grid's dynamics halves\n\n```bash\n{command}\n```\n\n"
        f"## C3 (dynamics half alone)\n\n{md_table(c3)}\n\n"
        f"## C4 (with each mask; mean over mask1-mask6)\n\n{md_table(c4)}\n"
    )


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--belief", default="walker2d")
    p.add_argument("--agents", nargs="+", default=["nominal", "robust_single"])
    p.add_argument("--dynamics", nargs="+", default=DYNAMICS)
    p.add_argument("--observations", nargs="+", default=OBSERVATIONS)
    p.add_argument("--episodes", type=int, default=8)
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    command = shlex.join(["python", "benchmarks/belief/measure.py", *(argv or sys.argv[1:])])
    df = measure(args)
    args.out.mkdir(parents=True, exist_ok=True)
    df.to_csv(args.out / "metrics.csv", index=False)
    (args.out / "summary.md").write_text(summary_md(df, command))
    print((args.out / "summary.md").read_text())


if __name__ == "__main__":
    main()
