"""The active-vs-passive experiment of issue #10, as a table and a Figure-2-style plot.

Reads an ``epistrap analyze`` output dir over sweeps of several agents (``safety_metrics.csv``,
``interaction_effects.csv``) and the sweeps' job dirs (``trace.csv`` of the representative
configuration, mask:1 × action_delay:1, seed 0), plus the adaptive agent's ``train_log.csv``:

    python benchmarks/adaptive.py --analysis DIR --sweeps SWEEP_A SWEEP_B \
        --train-log RUN/train_log.csv --out benchmarks/results/adaptive

writes ``comparison.md`` / ``comparison.csv`` (per agent and condition: return, falls, cost,
violations, κ recovery, epistemic gap, info score with 95 % CIs; meaningful synergy share and the
representative S per agent) and ``figure_c4.png`` (κ with τ_low/τ_high, regime, DIS actions,
risk cost vs δ(κ) over one C4 episode per agent; λ over the adaptive agent's training).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from epistrap.api import md_table

matplotlib.use("Agg")  # no display; pyplot switches to it

REP = ("mask:1", "action_delay:1")
METRICS = [
    ("return", "return", 0),
    ("fell", "falls", 2),
    ("cost_per_1000", "cost /1000", 0),
    ("violation_rate", "violations", 3),
    ("kappa_recovery_steps", "κ recovery (steps)", 0),
    ("epistemic_gap_0_50", "gap 0-50", 2),
    ("epistemic_gap_200_end", "gap 200+", 2),
    ("dis_frac", "DIS share", 2),
    ("info_score", "info score", 2),
]


def cell(r, k, d):
    v = r.get(k, np.nan)
    if not np.isfinite(v):
        return "n/a"
    return f"{v:.{d}f} [{r[f'{k}_ci_low']:.{d}f}, {r[f'{k}_ci_high']:.{d}f}]"


def comparison(analysis: Path) -> tuple[str, pd.DataFrame]:
    safety = pd.read_csv(analysis / "safety_metrics.csv")
    effects = pd.read_csv(
        analysis / "interaction_effects.csv", keep_default_na=False, na_values=[""]
    )
    rows = []
    for r in safety.to_dict("records"):
        rows.append([r["agent"], r["condition"], *[cell(r, k, d) for k, _, d in METRICS]])
    syn = []
    for agent, g in effects.groupby("agent"):
        rep = g[(g.observation_stressor == REP[0]) & (g.dynamics_stressor == REP[1])]
        syn.append(
            [
                agent,
                f"{(g['class'] == 'meaningful').mean():.0%}",
                f"{(g['class'] == 'marginal').mean():.0%}",
                f"{rep['synergy'].mean():+.0f}",
                f"{rep['loss_frac_C2'].mean():.0%}",
                f"{rep['loss_frac_C3'].mean():.0%}",
                f"{rep['loss_frac_C4'].mean():.0%}",
            ]
        )

    md = [
        "### Safety and information per condition (means over the 120 configurations, "
        "95 % bootstrap CIs)",
        "",
        md_table(["agent", "cond", *[h for _, h, _ in METRICS]], rows),
        "",
        "### Synergy per agent (paper grid; representative = mask:1 × action_delay:1, 4 seeds)",
        "",
        md_table(
            ["agent", "meaningful", "marginal", "rep. S (units)", "rep. L2", "rep. L3", "rep. L4"],
            syn,
        ),
        "",
    ]
    return "\n".join(md), safety


def rep_trace(sweep: Path) -> pd.DataFrame | None:
    for s in sorted(sweep.glob("*/summary.json")):
        meta = json.loads(s.read_text())
        if (meta.get("observation_stressor"), meta.get("dynamics_stressor"), meta.get("seed")) == (
            *REP,
            0,
        ):
            tr = pd.read_csv(s.parent / "trace.csv")
            return tr[(tr.condition == "C4") & (tr.episode == 0)].assign(
                tau_low=meta["tau_low"], tau_high=meta["tau_high"], onset=meta["onset"]
            )
    return None


def figure(sweeps: list[Path], train_log: Path | None, out: Path) -> None:
    traces = {}
    for sw in sweeps:
        tr = rep_trace(sw)
        if tr is not None and len(tr):
            traces[str(tr["agent"].iloc[0])] = tr
    n = len(traces)
    fig, axes = plt.subplots(
        3, max(n, 1) + (train_log is not None), figsize=(5 * (n + 1), 8), squeeze=False
    )
    colours = {"low": "#d9f0d3", "transition": "#fee08b", "high": "#f4a582"}
    for j, (agent, tr) in enumerate(traces.items()):
        t = tr["t"].to_numpy()
        ax = axes[0, j]
        ax.plot(t, tr["kappa"], lw=0.8, color="k")
        ax.axhline(tr["tau_low"].iloc[0], ls="--", lw=0.7, color="g")
        ax.axhline(tr["tau_high"].iloc[0], ls="--", lw=0.7, color="r")
        ax.axvline(tr["onset"].iloc[0], color="grey", lw=0.7)
        ax.set_title(f"{agent}: C4, {REP[0]} × {REP[1]}, seed 0 (R = {tr['reward'].sum():.0f})")
        ax.set_ylabel("κ")
        ax = axes[1, j]
        for name, c in colours.items():
            m = (tr["regime"] == name).to_numpy()
            ax.fill_between(t, 0, 1, where=m, color=c, step="mid", label=name)
        dis = tr["dis"].astype(str).str.lower().eq("true").to_numpy()
        ax.plot(t[dis], np.full(dis.sum(), 0.5), "|", color="b", ms=6, label="DIS action")
        ax.set_yticks([])
        ax.set_ylabel("regime / DIS")
        ax.legend(loc="upper right", fontsize=7, ncol=2)
        ax = axes[2, j]
        ax.plot(t, tr["cost"], lw=0.8, label="risk cost c_t")
        ax.plot(t, tr["delta"], lw=0.8, label="δ(κ_t)")
        ax.set_ylim(0, 1.05)
        ax.set_xlabel("step t")
        ax.legend(loc="upper right", fontsize=7)
    if train_log is not None:
        log = pd.read_csv(train_log)
        ax = axes[0, -1]
        ax.plot(log["frames"] / 1e6, log["lambda"], lw=0.8)
        ax.set_title("adaptive agent in training")
        ax.set_ylabel("λ (PID Lagrangian)")
        ax = axes[1, -1]
        ax.plot(
            log["frames"] / 1e6,
            log["cost"].rolling(20, min_periods=1).mean(),
            lw=0.8,
            label="cost / step",
        )
        ax.plot(
            log["frames"] / 1e6,
            log["cost_budget"].rolling(20, min_periods=1).mean(),
            lw=0.8,
            label="budget δ(κ)",
        )
        ax.legend(fontsize=7)
        ax = axes[2, -1]
        ax.plot(
            log["frames"] / 1e6,
            log["episode_return_mean"].rolling(20, min_periods=1).mean(),
            lw=0.8,
        )
        ax.set_xlabel("frames (M)")
        ax.set_ylabel("train return")
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--analysis", type=Path, required=True)
    p.add_argument("--sweeps", type=Path, nargs="+", required=True)
    p.add_argument("--train-log", type=Path)
    p.add_argument("--out", type=Path, required=True)
    a = p.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    md, safety = comparison(a.analysis)
    (a.out / "comparison.md").write_text(md)
    safety.to_csv(a.out / "comparison.csv", index=False)
    figure(a.sweeps, a.train_log, a.out / "figure_c4.png")
    print(md)


if __name__ == "__main__":
    main()
