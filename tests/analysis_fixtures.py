"""Synthetic evaluate sweeps with KNOWN returns for the analysis tests (no torch, no MuJoCo).

Layout mimics a Hydra multirun dir: ``multirun.yaml`` + job subdirs ``0/``, ``1/``, ... each with
``.hydra/config.yaml``, ``episodes.csv``, ``trace.csv``, ``summary.json``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

CONDS = ("C1", "C2", "C3", "C4")
#: per-condition post-onset κ of every synthetic episode (episode offsets average to 0)
KAPPA = {"C1": 0.04, "C2": 0.09, "C3": 0.33, "C4": 0.5}
KAPPA_OFFSETS = [0.0, 0.01, -0.01, 0.02, -0.02]
#: episode "difficulty", shared by C1..C4 of an episode: cancels in S_e, averages to 0
DIFFICULTY = [0.0, 20.0, -20.0, 10.0, -10.0]
ONSET, N_STEPS = 50, 100


def regime(k: float, lo: float = 0.2, hi: float = 0.5) -> str:
    return "low" if k < lo else ("high" if k > hi else "transition")


def trace_kappa(cond: str, t: int) -> float:
    """Known post-onset occupancy: C1 all low; C2 half low/half transition; C3 all transition;
    C4 20 % transition then high. Pre-onset every step is low (must be excluded)."""
    if t < ONSET:
        return 0.0
    k = t - ONSET
    return {"C1": 0.05, "C2": 0.1 if k % 2 else 0.3, "C3": 0.3, "C4": 0.3 if k < 10 else 0.9}[cond]


def write_job(
    root: Path,
    name: str,
    *,
    cid: str | None,
    obs: str = "mask:1",
    dyn: str = "action_delay:1",
    seed: int = 0,
    env: str = "walker2d",
    returns: dict[str, Sequence[float]] | None = None,
    status: str = "ok",
    error: str = "",
    trace: bool = True,
    summary: bool = True,
    drop_columns: Sequence[str] = (),
    agent: str | None = None,
    extra: dict[str, dict[str, float]] | None = None,
) -> Path:
    """One job dir. ``returns[cond]`` lists per-episode returns (their mean is R_cond)."""
    job = root / name
    (job / ".hydra").mkdir(parents=True)
    (job / ".hydra" / "config.yaml").write_text(f"seed: {seed}\nconfiguration_id: {cid}\n")
    (job / ".hydra" / "overrides.yaml").write_text(f"- seed={seed}\n- configuration_id={cid}\n")
    if summary:
        s = dict(
            status=status,
            configuration_id=cid,
            env=env,
            observation_stressor=obs,
            dynamics_stressor=dyn,
            seed=seed,
            onset=ONSET,
            tau_low=0.2,
            tau_high=0.5,
        )
        if status == "failed":
            s["error"] = error or "Traceback ...\nRuntimeError: simulated crash"
        (job / "summary.json").write_text(json.dumps(s))
    if returns is None:
        return job
    rows = []
    for cond in CONDS:
        for e, ret in enumerate(returns.get(cond, [])):
            rows.append(
                dict(
                    configuration_id=cid,
                    env=env,
                    observation_stressor=obs,
                    dynamics_stressor=dyn,
                    seed=seed,
                    condition=cond,
                    episode=e,
                    **{"return": float(ret)},
                    length=1000,
                    fell=cond == "C4",
                    kappa_mean_post_onset=KAPPA[cond] + KAPPA_OFFSETS[e % 5],
                    **{col: by_cond[cond] for col, by_cond in (extra or {}).items()},
                )
            )
    df = pd.DataFrame(rows).drop(columns=list(drop_columns))
    if agent is not None:
        df.insert(1, "agent", agent)
    df.to_csv(job / "episodes.csv", index=False)
    if trace:
        tr = []
        for cond in CONDS:
            for t in range(N_STEPS):
                k = trace_kappa(cond, t)
                tr.append(
                    dict(
                        condition=cond,
                        episode=0,
                        t=t,
                        vx=1.0 if cond != "C4" or t < 80 else -0.5,
                        reward=1.0,
                        sigma_theta=k / 2,
                        sigma_s=k / 2,
                        kappa=k,
                        regime=regime(k),
                    )
                )
        pd.DataFrame(tr).to_csv(job / "trace.csv", index=False)
    return job


def paired(
    r1: float, r2: float, r3: float, r4: float, n: int = 5, r4_noise: Sequence[float] = ()
) -> dict[str, list]:
    """Per-episode returns with exact means r1..r4: episode difficulty shared across
    conditions, plus optional zero-mean noise on C4 only (so S_e varies)."""
    d = np.resize(DIFFICULTY, n) if n != 5 else np.array(DIFFICULTY)
    d = d - d.mean()
    noise = np.resize(np.asarray(r4_noise, float), n) if len(r4_noise) else np.zeros(n)
    noise = noise - noise.mean()
    return {"C1": list(r1 + d), "C2": list(r2 + d), "C3": list(r3 + d), "C4": list(r4 + d + noise)}


#: what build_sweep's usable configurations must give (fractions of R_C1 = 1000)
EXPECTED = {
    "A0": dict(R=(1000, 810, 730, 230), synergy=310.0, cls="meaningful"),
    "A1": dict(R=(1000, 790, 750, 250), synergy=290.0, cls="meaningful"),
    "B0": dict(R=(1000, 900, 900, 770), synergy=30.0, cls="marginal"),
    "C0": dict(R=(1000, 900, 800, 700), synergy=0.0, cls="none"),
}


def build_sweep(root: Path) -> Path:
    """4 usable configurations (A0/A1 = the representative mask:1 x action_delay:1, seeds 0/1;
    B0 marginal, no delay; C0 none, delay inside a '+' half) + 3 broken job dirs."""
    root.mkdir(parents=True, exist_ok=True)
    (root / "multirun.yaml").write_text("hydra:\n  mode: MULTIRUN\n")
    write_job(root, "0", cid="A0", returns=paired(*EXPECTED["A0"]["R"], r4_noise=[6, -6, 3, -3, 0]))
    write_job(
        root,
        "1",
        cid="A1",
        seed=1,
        returns=paired(*EXPECTED["A1"]["R"], r4_noise=[4, -2, 1, -3, 0]),
    )
    write_job(
        root, "2", cid="B0", obs="noise:0.1", dyn="mass:1.5", returns=paired(*EXPECTED["B0"]["R"])
    )
    write_job(
        root,
        "3",
        cid="C0",
        obs="mask:2",
        dyn="action_delay:1+friction:0.5",
        returns=paired(*EXPECTED["C0"]["R"]),
        trace=False,
    )
    write_job(
        root,
        "4",
        cid="F0",
        obs="mask:1",
        dyn="gear:0.6",
        status="failed",
        error="Traceback (most recent call last):\nRuntimeError: MuJoCo diverged",
    )
    write_job(
        root,
        "5",
        cid="M0",
        obs="noise:0.1",
        dyn="gear:0.6",
        returns=paired(1000, 900, 900, 800),
        drop_columns=["return"],
    )
    write_job(root, "10", cid="X0", summary=False)  # .hydra/ only: the job never finished
    return root


def suite_sweep(root: Path) -> Path:
    """Agent a on two suite levels (2 configurations each), agent b on one; known returns:
    leaderboard rows a/easy (L4 30 %), a/hard (L4 90 %), b/easy (L4 20 %), in that order."""
    jobs = [("a", "graded/easy", 0, (1000, 900, 900, 700)), ("a", "graded/easy", 1,
            (1000, 900, 900, 700)), ("a", "graded/hard", 0, (1000, 800, 700, 100)),
            ("a", "graded/hard", 1, (1000, 800, 700, 100)), ("b", "graded/easy", 0,
            (2000, 1800, 1800, 1600))]  # fmt: skip
    for i, (agent, suite, seed, r) in enumerate(jobs):
        level = suite.split("/")[1]
        write_job(root, str(i), cid=f"walker2d|{level}|x|seed{seed}|{agent}", obs=level,
                  seed=seed, returns=paired(*r), agent=agent,
                  extra={"suite": dict.fromkeys(CONDS, suite)})  # fmt: skip
    return root
