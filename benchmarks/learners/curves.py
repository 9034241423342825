"""Training curves of learners side by side (#36): the train logs' episode return against
frames and against wall-clock seconds, one line per run, plus a table of each run's frames,
wall-clock, frames/s and last returns. Only reads run dirs (what `epistrap train` wrote).

    python benchmarks/learners/curves.py --out benchmarks/results/issue36 \
        ppo_robust=/work/runs/robust_single_long_s0 sac_robust=/work/runs/sac_robust_single_s0
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from epistrap.api import read_run_csv


def load(run_dir: Path) -> pd.DataFrame:
    log = read_run_csv(run_dir, "train_log.csv")  # or train_log.csv.gz (kept results)
    return log.dropna(subset=["episode_return_mean"])


def summary(name: str, log: pd.DataFrame, window: int = 10) -> dict:
    last = log.tail(window)
    return {"run": name, "frames": int(log.frames.iloc[-1]), "wall_s": float(log.wall_s.iloc[-1]),
            "frames_per_s": float(log.frames.iloc[-1] / log.wall_s.iloc[-1]),
            "return_last": float(last.episode_return_mean.mean()),
            "length_last": float(last.episode_length_mean.mean())}  # fmt: skip


def plot(runs: dict[str, pd.DataFrame], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    for name, log in runs.items():
        smooth = log.episode_return_mean.rolling(10, min_periods=1).mean()
        axes[0].plot(log.frames / 1e6, smooth, label=name)
        axes[1].plot(log.wall_s / 60, smooth, label=name)
    axes[0].set_xlabel("frames (M)")
    axes[1].set_xlabel("wall-clock (min)")
    for ax in axes:
        ax.set_ylabel("training episode return (10-row mean)")
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("runs", nargs="+", metavar="NAME=RUN_DIR")
    args = p.parse_args()
    runs = {}
    for item in args.runs:
        name, _, d = item.partition("=")
        try:
            runs[name] = load(Path(d))
        except FileNotFoundError as err:
            raise SystemExit(f"curves.py: {err}") from None
    args.out.mkdir(parents=True, exist_ok=True)
    table = pd.DataFrame([summary(n, log) for n, log in runs.items()])
    table.to_csv(args.out / "learners.csv", index=False)
    plot(runs, args.out / "learners.png")
    print(table.to_string(index=False))


if __name__ == "__main__":
    main()
