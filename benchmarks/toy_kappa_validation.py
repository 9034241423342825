"""Does the κ proxy (σ_θ + σ_s, paper Eq. kappa_approx) rank configurations like the exact
κ = I(s; θ | b_t) (Eq. kappa_compound)? Checked on the Figure-1 toy robot, where b_t is exact.

For every configuration (p_drop, action delay τ, efficiency shift) the same episodes feed
(a) the exact joint filter -> I(s; θ | b_t) after each post-onset transition, and
(b) a KappaEstimator pre-trained on T_pre baseline transitions of the toy without stressors,
with σ_s from the configured stressor: PO := p_drop (the toy's PO-equivalent), delay := τ.
Output: per-configuration table and Spearman ρ between configuration-mean post-onset κ and
exact I, in ``<out>/toy_kappa_validation.csv`` and ``.md``.

    python benchmarks/toy_kappa_validation.py --episodes 16 --out benchmarks/results
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import torch
from scipy.stats import spearmanr

from epistrap.api import (
    KappaConfig,
    KappaEstimator,
    ToyRobotEnv,
    atomic_write_csv,
    atomic_write_text,
    entropies,
    md_table,
    truth_nll,
)

#: open-loop square-ish wave of commanded velocities (cells/step), period 20, net displacement 0
PATTERN = [1] * 5 + [2] * 5 + [-1] * 5 + [-2] * 5


def policy(t: int) -> int:
    return PATTERN[t % len(PATTERN)]


def floats(text: str):
    return [float(x) for x in text.split(",") if x.strip()]


def parse(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument(
        "--episodes", type=int, default=16, help="episodes per configuration (paired seeds)"
    )
    p.add_argument("--steps", type=int, default=150, help="steps per episode")
    p.add_argument(
        "--onset", type=int, default=40, help="step index at which both stressor halves start"
    )
    p.add_argument(
        "--p-drop", type=floats, default=[0.0, 0.3, 0.6, 0.9], help="sensor drop probabilities"
    )
    p.add_argument("--delays", type=floats, default=[0, 1, 2, 3], help="action delays τ (steps)")
    p.add_argument(
        "--shifts", type=floats, default=[0.0, 0.25, 0.5], help="wheel-efficiency shifts"
    )
    p.add_argument("--sensor-std", type=float, default=1.0, help="position sensor noise (cells)")
    p.add_argument("--t-pre", type=int, default=300, help="baseline transitions for pre-training")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--kappa",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a KappaConfig field for the proxy, "
        "e.g. --kappa sigma_theta=nll --kappa noise_floor=holdout",
    )
    p.add_argument("--name", default="toy_kappa_validation", help="output file stem")
    p.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results")
    return p.parse_args(argv)


def make_env(args, p_drop=0.0, delay=0, shift=0.0) -> ToyRobotEnv:
    return ToyRobotEnv(
        onset=args.onset,
        max_steps=args.steps,
        p_drop=p_drop,
        delay=int(delay),
        shift=shift,
        sensor_std=args.sensor_std,
    )


def pretrain(args) -> KappaEstimator:
    """KappaEstimator (paper defaults) on the first t_pre transitions of stressor-free episodes."""
    import dataclasses

    fields = {f.name: f.type for f in dataclasses.fields(KappaConfig)}
    extra = {}
    for kv in args.kappa:
        k, _, v = kv.partition("=")
        if k not in fields:
            raise SystemExit(f"toy_kappa_validation.py: error: unknown kappa field {k!r}")
        default = getattr(KappaConfig(), k)
        extra[k] = type(default)(v) if not isinstance(default, str) else v
    est = KappaEstimator(
        KappaConfig(**{"name": "ensemble", "t_pre": args.t_pre, "seed": args.seed, **extra}),
        obs_dim=2,
        act_dim=1,
    )
    obs_eps, act_eps, n, i = [], [], 0, 0
    while n < args.t_pre:
        env = make_env(args)
        o, _ = env.reset(seed=10_000 + args.seed * 1000 + i)  # disjoint from evaluation seeds
        obs, acts = [o], []
        for t in range(args.steps):
            acts.append([policy(t)])
            o, _, _, trunc, _ = env.step(policy(t) + env.max_speed)
            obs.append(o)
        obs_eps.append(np.array(obs))
        act_eps.append(np.array(acts, dtype=float))
        n, i = n + args.steps, i + 1
    est.pretrain(obs_eps, act_eps)
    return est


def run_configuration(args, est: KappaEstimator, p_drop: float, delay: int, shift: float) -> dict:
    n = args.episodes
    envs = [make_env(args, p_drop, delay, shift) for _ in range(n)]
    filters = [e.make_filter() for e in envs]
    obs = np.zeros((n, 2))
    for i, (e, f) in enumerate(zip(envs, filters, strict=False)):
        o, info = e.reset(seed=args.seed * 100_000 + i)  # paired across configurations
        obs[i] = o
        f.reset(info["reading"])
    est.reset(n)
    rec = {
        k: []
        for k in ("kappa", "sigma_theta", "sigma_s", "mse", "I", "H_s", "H_theta", "dropped", "nll")
    }
    for t in range(args.steps):
        cmd = policy(t)
        nxt, ent = np.zeros((n, 2)), []
        dropped = []
        for i, (e, f) in enumerate(zip(envs, filters, strict=False)):
            o, _, _, _, info = e.step(cmd + e.max_speed)
            nxt[i] = o
            joint = f.step(cmd, info["reading"])
            ent.append(entropies(joint))
            th = info["privileged"]["theta"]
            ent[-1]["nll"] = truth_nll(joint, f.theta_index(th["eta"], th["action_delay"]))
            dropped.append(info["reading"] is None)
        out = est.step(
            obs,
            np.full((n, 1), float(cmd)),
            nxt,
            active=np.full(n, t >= args.onset),
            masked_dims=[],
            delay_steps=int(delay),
            po=p_drop,
        )
        obs = nxt
        if t >= args.onset:  # post-onset: transition t and the belief after o_{t+1}
            for k in ("kappa", "sigma_theta", "sigma_s", "mse"):
                rec[k].append(out[k])
            rec["I"].append([x["I"] for x in ent])
            rec["H_s"].append([x["H_s"] for x in ent])
            rec["H_theta"].append([x["H_theta"] for x in ent])
            rec["dropped"].append(dropped)
            rec["nll"].append([x["nll"] for x in ent])
    m = {k: float(np.mean(v)) for k, v in rec.items()}
    cond = {(False, False): "C1", (True, False): "C2", (False, True): "C3", (True, True): "C4"}[
        (p_drop > 0, delay > 0 or shift > 0)
    ]
    return {
        "condition": cond,
        "p_drop": p_drop,
        "delay": int(delay),
        "shift": shift,
        "kappa_mean": m["kappa"],
        "sigma_theta_mean": m["sigma_theta"],
        "sigma_s_mean": m["sigma_s"],
        "mse_mean": m["mse"],
        "kappa_p95": float(np.quantile(rec["kappa"], 0.95)),
        "I_exact_mean": m["I"],
        "I_exact_max": float(np.max(rec["I"])),
        "H_s_mean": m["H_s"],
        "H_theta_mean": m["H_theta"],
        "drop_rate": m["dropped"],
        # exact belief vs truth (#10 epistemic gap): −log b(θ_true), early / late after onset
        **{
            f"belief_truth_nll_{lo}_{hi or 'end'}": float(np.mean(rec["nll"][lo:hi]))
            for lo, hi in ((0, 10), (10, 50), (50, None))
        },
    }


def df_table(df: pd.DataFrame) -> str:
    """Markdown table of a frame (index as first column), floats to 3 decimals."""
    df = df.reset_index()

    def cell(v):
        return f"{v:.3f}" if isinstance(v, (float, np.floating)) else str(v)

    rows = [[cell(v) for v in row] for row in df.itertuples(index=False)]
    return md_table([str(c) for c in df.columns], rows)


def rho(df: pd.DataFrame, col: str) -> tuple:
    r = spearmanr(df[col], df["I_exact_mean"])
    return float(r.statistic), float(r.pvalue)


def report(df: pd.DataFrame, args, est: KappaEstimator, seconds: float, cmd: str) -> str:
    rk, pk = rho(df, "kappa_mean")
    rt, pt = rho(df, "sigma_theta_mean")
    rs, ps = rho(df, "sigma_s_mean")
    # breaks are judged on excess over the stressor-free configuration (C1 has I > 0 too: the
    # filter does not know whether a fault happened at onset)
    base = df[df["condition"] == "C1"].iloc[0]
    d_kappa, d_i = df["kappa_mean"] - base["kappa_mean"], df["I_exact_mean"] - base["I_exact_mean"]
    false_alarm = df[(d_kappa >= 0.2) & (d_i < 0.01)]
    missed = df[(d_kappa < 0.2) & (d_i >= 0.5 * d_i.max())]
    clean = df[df["p_drop"] == 0]
    r_clean = spearmanr(clean["kappa_mean"], clean["I_exact_mean"]).statistic
    lossy = df[df["p_drop"] > 0]
    r_lossy = spearmanr(lossy["kappa_mean"], lossy["I_exact_mean"]).statistic
    theta_by_shift = lossy.groupby("shift")["sigma_theta_mean"].mean()
    i_by_delay = df[df["p_drop"] > 0].groupby("delay")["I_exact_mean"].mean()
    by_cond = df.groupby("condition")[
        ["kappa_mean", "sigma_theta_mean", "sigma_s_mean", "I_exact_mean"]
    ].mean()
    rows_c = df.groupby("condition").apply(
        lambda g: (
            spearmanr(g["kappa_mean"], g["I_exact_mean"]).statistic if len(g) > 2 else float("nan")
        ),
        include_groups=False,
    )
    fmt = df_table
    lines = [
        "# κ proxy vs exact I(s; θ | b) on the toy robot",
        "",
        f"Command: `{cmd}`  ({seconds:.0f} s, {len(df)} configurations x {args.episodes} "
        f"episodes x {args.steps} steps, onset {args.onset}; pre-training μ0={est.mu0:.3f}, "
        f"σ0={est.sigma0:.3f} on T_pre={args.t_pre} stressor-free transitions)",
        "",
        "Post-onset means per configuration; PO := p_drop, delay := τ for σ_s; masked_dims = [] "
        "(the toy's sensor loss is a stochastic drop, not a fixed mask). Policy: open-loop "
        f"command pattern {PATTERN[::5]} x5 steps each. Exact filter: knows the model and the "
        "onset, and that θ = (η, τ) is redrawn uniformly over {1, 0.75, 0.5} x {0..3} at onset; "
        "not the true shift or delay. I in nats.",
        "",
        "## Spearman rank correlation with exact post-onset I (over configurations)",
        "",
        md_table(
            ["proxy", "ρ", "p"],
            [
                ["κ = σ_θ + σ_s", f"{rk:.3f}", f"{pk:.2g}"],
                ["σ_θ alone", f"{rt:.3f}", f"{pt:.2g}"],
                ["σ_s alone", f"{rs:.3f}", f"{ps:.2g}"],
            ],
        ),
        "",
        "Within condition class (ρ of κ vs I): "
        + ", ".join(f"{c}: {v:.2f}" for c, v in rows_c.items()),
        "",
        "## Means by condition class",
        "",
        fmt(by_cond),
        "",
        "## Epistemic gap of the exact belief (#10): −log b_t(θ_true) after onset, nats",
        "",
        "0 = the exact filter is certain of the true θ; log 12 = 2.48 = uniform over the θ grid. "
        "Mean over configurations of each class, by steps since onset:",
        "",
        fmt(
            df.groupby("condition")[
                [c for c in df.columns if c.startswith("belief_truth_nll")]
            ].mean()
        ),
        "",
        "## Where the proxy breaks",
        "",
        f"Judged on excess over C1 (κ_C1 = {base['kappa_mean']:.3f}, "
        f"I_C1 = {base['I_exact_mean']:.3f} nats).",
        "",
        f"- Without sensor loss (p_drop = 0, {len(clean)} configurations) ρ(κ, I) = "
        f"{r_clean:.2f}; with sensor loss ({len(lossy)}) ρ = {r_lossy:.2f}. The overall ρ is "
        "carried by p_drop, which raises both.",
        "- σ_θ with sensor loss, mean by shift: "
        + ", ".join(f"{k:g}: {v:.3f}" for k, v in theta_by_shift.items())
        + " (a dropped reading becomes 0, so Δo outliers saturate σ_θ whatever the dynamics).",
        "- exact I with sensor loss, mean by delay τ: "
        + ", ".join(f"{k}: {v:.3f}" for k, v in i_by_delay.items())
        + " (σ_s grows linearly in τ; the exact coupling does not).",
        "",
        f"False alarms, Δκ ≥ 0.2 (a regime step at Walker's τ_low) while ΔI < 0.01 nats: "
        f"{len(false_alarm)} of {len(df)} configurations.",
        "",
        fmt(
            false_alarm[
                [
                    "condition",
                    "p_drop",
                    "delay",
                    "shift",
                    "kappa_mean",
                    "sigma_theta_mean",
                    "sigma_s_mean",
                    "I_exact_mean",
                ]
            ].set_index("condition")
        )
        if len(false_alarm)
        else "(none)",
        "",
        f"Misses, Δκ < 0.2 while ΔI ≥ 50 % of the largest ΔI: {len(missed)} configurations.",
        "",
        fmt(
            missed[
                ["condition", "p_drop", "delay", "shift", "kappa_mean", "I_exact_mean"]
            ].set_index("condition")
        )
        if len(missed)
        else "(none)",
        "",
        "## All configurations",
        "",
        fmt(df.set_index("condition")),
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    args = parse(argv)
    torch.set_num_threads(1)
    t0 = time.time()
    est = pretrain(args)
    rows = [
        run_configuration(args, est, p, int(d), s)
        for p, d, s in itertools.product(args.p_drop, args.delays, args.shifts)
    ]
    df = pd.DataFrame(rows)
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_csv(df, args.out / f"{args.name}.csv", float_format="%.6g")
    cmd = "python benchmarks/toy_kappa_validation.py " + " ".join(
        sys.argv[1:] if argv is None else argv
    )
    md = report(df, args, est, time.time() - t0, cmd.strip())
    atomic_write_text(args.out / f"{args.name}.md", md)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
