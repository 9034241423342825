"""Foundation benchmark: LSTM-PPO on Walker2d-v5 C1, learning curve and throughput.

Runs ``epistrap train experiment=learning_curve`` (1M frames, async collector) into
``--out`` (resumable: rerun the same command and it continues from ``checkpoint.pt``), then
writes ``learning_curve.png`` and ``learning_curve.json`` (final mean return over the last
50k frames, frames/s including updates) next to the run.

    python benchmarks/learning_curve.py --out benchmarks/results/learning_curve
    python benchmarks/learning_curve.py --frames 200000 --out /tmp/lc   # shorter
Targets (issue #2): mean return >= 2500 at 1M frames; >= 2000 frames/s including updates.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import pandas as pd

matplotlib.use("Agg")  # no display; pyplot switches to it


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--out", default="benchmarks/results/learning_curve", help="run dir (Hydra run dir)"
    )
    ap.add_argument("--frames", type=int, default=1_000_000, help="total training frames")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--plot-only", action="store_true", help="only re-plot an existing run")
    ap.add_argument("overrides", nargs="*", help="extra Hydra overrides, e.g. agent.collector=sync")
    args = ap.parse_args()
    out = Path(args.out).resolve()

    if not args.plot_only:
        cmd = [
            sys.executable,
            "-m",
            "epistrap.cli",
            "train",
            "experiment=learning_curve",
            f"agent.total_frames={args.frames}",
            f"seed={args.seed}",
            f"hydra.run.dir={out}",
            *args.overrides,
        ]
        if (out / "checkpoint.pt").is_file():
            cmd.append(f"resume={out / 'checkpoint.pt'}")
        print("+", " ".join(cmd), flush=True)
        subprocess.run(cmd, check=True)

    log = pd.read_csv(out / "train_log.csv")
    window = log[log.frames > log.frames.max() - 50_000]
    steady = log[log.frames > 20_000]  # exclude start-up (process spawn, first batch)
    result = {
        "frames": int(log.frames.max()),
        "final_return_mean_last_50k_frames": float(window.episode_return_mean.mean()),
        "best_return_mean": float(log.episode_return_mean.max()),
        "fps_mean_including_updates": float(steady.fps.mean()),
        "fps_overall_wall": float(log.frames.max() / log.wall_s.max()) if "wall_s" in log else None,
        "wall_s": float(log.wall_s.max()),
        "command": " ".join(sys.argv),
    }
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    ax[0].plot(log.frames, log.episode_return_mean, lw=0.8, alpha=0.5, label="per batch")
    ax[0].plot(
        log.frames,
        log.episode_return_mean.rolling(20, min_periods=1).mean(),
        lw=2,
        label="rolling mean (20)",
    )
    ax[0].axhline(2500, ls="--", c="gray", lw=1, label="target 2500")
    ax[0].set(xlabel="frames", ylabel="episode return", title="LSTM-PPO, Walker2d-v5 C1")
    ax[0].legend()
    ax[1].plot(log.frames, log.fps, lw=1)
    ax[1].axhline(2000, ls="--", c="gray", lw=1, label="target 2000")
    ax[1].set(xlabel="frames", ylabel="frames/s (incl. updates)", title="throughput, 2 CPU cores")
    ax[1].legend()
    fig.tight_layout()
    fig.savefig(out / "learning_curve.png", dpi=110)
    (out / "learning_curve.json").write_text(json.dumps(result, indent=2))
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
