"""LSTM vs GRU vs LRU on the paper's grid (issue #12): a table and a figure from `epistrap analyze`.

    # train (same frames, same recipe per row), then the paper grid per agent with its label:
    epistrap train experiment=robust_single agent=gru_ppo \
        hydra.run.dir=benchmarks/results/memories/gru_robust_single
    epistrap multirun checkpoint=benchmarks/results/memories/gru_robust_single \
        agent_label=gru_robust_single hydra.sweep.dir=multirun/memories/gru_robust_single
    epistrap analyze multirun/memories/*  --out benchmarks/results/memories/analysis
    python benchmarks/memories.py --analysis benchmarks/results/memories/analysis \
        --runs benchmarks/results/memories --out benchmarks/results/memories/memories

Per agent: training frames/s (its own run, including updates) and parameter count (actor +
critic), R_C1, C3 loss per action delay (1, 2, 3 steps; mean over observation halves and seeds,
95 % bootstrap CI over configurations), C4 meaningful share and mean synergy, κ by condition.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import torch

from epistrap.api import md_table, read_run_csv

matplotlib.use("Agg")  # no display; pyplot switches to it


def boot_ci(x: np.ndarray, n: int = 2000, seed: int = 0) -> tuple[float, float]:
    """95 % BCa CI of mean(x). Not epistrap.analysis.stats.bootstrap_mean_ci, which differs: it
    resamples with np.random.default_rng(seed) where this uses scipy's random_state=seed (a
    RandomState: other draws, so other CIs than the committed memories_*.md), drops NaNs, gives
    (nan, nan) for one value (this: the value), treats only an exactly constant x as degenerate
    (this: np.allclose) and falls back to the percentile method where BCa is not finite."""
    from scipy.stats import bootstrap

    x = np.asarray(x, float)
    if len(x) < 2 or np.allclose(x, x[0]):
        return float(x.mean()), float(x.mean())
    r = bootstrap((x,), np.mean, n_resamples=n, method="BCa", random_state=seed)
    return float(r.confidence_interval.low), float(r.confidence_interval.high)


def run_facts(run_dir: Path) -> dict:
    s = json.loads((run_dir / "summary.json").read_text())
    ckpt = torch.load(run_dir / "checkpoint.pt", map_location="cpu", weights_only=False)
    params = sum(
        v.numel()
        for k, v in {**ckpt["actor"], **{f"c.{k}": v for k, v in ckpt["critic"].items()}}.items()
        if v.dtype.is_floating_point
        and "obs_norm" not in k
        and not k.endswith(("mean", "var", "count"))
    )
    log = read_run_csv(run_dir, "train_log.csv")
    return {
        "frames": int(s["frames"]),
        "train_fps": float(log.frames.iloc[-1] / log.wall_s.iloc[-1]),
        "params": int(params),
        # a checkpoint's stored config, which predates agent.memory in old runs (LSTM then)
        "memory": ckpt["config"]["agent"].get("memory", "lstm"),
        "return_last10": s.get("final_return_mean_last10"),
    }


HEADER = [
    "agent",
    "memory",
    "frames",
    "params",
    "train frames/s",
    "R_C1",
    "C3 loss, delay 1",
    "delay 2",
    "delay 3",
    "C4 meaningful",
    "mean synergy",
    "κ C1 / C2 / C3 / C4",
]


def pct(v):
    return "n/a" if v != v else f"{100 * v:.0f} %"


def table_row(r: dict) -> list:
    cis = [
        f"{pct(r[f'C3_delay{d}'])} [{pct(r[f'C3_delay{d}_lo'])}, {pct(r[f'C3_delay{d}_hi'])}]"
        for d in (1, 2, 3)
    ]
    return [
        r["agent"],
        r.get("memory", "?"),
        f"{r.get('frames', 0):,}",
        f"{r.get('params', 0):,}",
        f"{r.get('train_fps', float('nan')):,.0f}",
        f"{r['R_C1']:.0f}",
        *cis,
        pct(r["meaningful"]),
        pct(r["synergy_frac_mean"]),
        " / ".join(f"{r[f'kappa_{c}']:.3f}" for c in ("C1", "C2", "C3", "C4")),
    ]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--analysis", required=True, help="epistrap analyze output dir (interaction_effects.csv)"
    )
    ap.add_argument(
        "--runs", required=True, help="dir holding one training run dir per agent label"
    )
    ap.add_argument("--out", required=True, help="output stem (.md, .csv, .png)")
    ap.add_argument(
        "--scaling",
        default=None,
        help="scaling.json: take training frames/s per memory from its "
        "side-by-side measurement instead of each run's own log",
    )
    args = ap.parse_args(argv)
    side = {}
    if args.scaling:
        for x in json.loads(Path(args.scaling).read_text())["results"].get("memory", []):
            side[x["agent"].replace("_ppo", "")] = x["frames_per_s"]
    fx = pd.read_csv(Path(args.analysis) / "interaction_effects.csv")
    kappa = pd.read_csv(Path(args.analysis) / "kappa_by_condition.csv")
    rows = []
    for agent, g in fx.groupby("agent", sort=False):
        facts = (
            run_facts(Path(args.runs) / agent)
            if (Path(args.runs) / agent / "summary.json").exists()
            else {}
        )
        row = {"agent": agent, **facts, "R_C1": float(g.R_C1.mean()), "configs": len(g)}
        if side and row.get("memory") in side:
            row["train_fps_run"], row["train_fps"] = row.get("train_fps"), side[row["memory"]]
        for d in (1, 2, 3):
            x = g[g.dynamics_stressor == f"action_delay:{d}"].loss_frac_C3.to_numpy()
            lo, hi = boot_ci(x) if len(x) else (np.nan, np.nan)
            row.update(
                {
                    f"C3_delay{d}": float(x.mean()) if len(x) else np.nan,
                    f"C3_delay{d}_lo": lo,
                    f"C3_delay{d}_hi": hi,
                }
            )
        row["meaningful"] = float((g["class"] == "meaningful").mean())
        row["synergy_frac_mean"] = float(g.synergy_frac.mean())
        kc = kappa[kappa.agent == agent] if "agent" in kappa.columns else kappa
        for c in ("C1", "C2", "C3", "C4"):
            k = kc[kc.condition == c]
            row[f"kappa_{c}"] = (
                float(k["kappa_mean"].mean()) if len(k) and "kappa_mean" in k else np.nan
            )
        rows.append(row)
    df = pd.DataFrame(rows)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(out.with_suffix(".csv"), index=False)

    lines = [md_table(HEADER, [table_row(r) for r in rows])]
    out.with_suffix(".md").write_text("\n".join(lines) + "\n")

    fig, ax = plt.subplots(figsize=(7, 3.6))
    w = 0.8 / max(len(rows), 1)
    for i, r in enumerate(rows):
        m = [r[f"C3_delay{d}"] for d in (1, 2, 3)]
        err = [
            [m[j] - r[f"C3_delay{d}_lo"] for j, d in enumerate((1, 2, 3))],
            [r[f"C3_delay{d}_hi"] - m[j] for j, d in enumerate((1, 2, 3))],
        ]
        ax.bar(
            np.arange(3) + i * w,
            np.multiply(m, 100),
            w,
            yerr=np.multiply(err, 100),
            capsize=3,
            label=r["agent"],
        )
    ax.set_xticks(np.arange(3) + w * (len(rows) - 1) / 2, [f"delay {d}" for d in (1, 2, 3)])
    ax.set_ylabel("C3 loss (% of R_C1)")
    ax.set_title("Action delay alone, paper grid (95 % BCa CI over configurations)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out.with_suffix(".png"), dpi=130)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
