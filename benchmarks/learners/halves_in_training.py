"""Which stressor halves a randomised run learns, and when (#36): the share of training episodes
that ran their full length (no fall) and their mean return, per half and per window of frames,
read from each run's train_episodes.csv. One line per run in each half's panel: a run that
learns masks while it keeps low gear shows both lines rising, one that forgets shows the drop.

    python benchmarks/learners/halves_in_training.py --out benchmarks/results/issue36/distil \
        6f=/work/runs/switch_anchor_s0 6g=/work/runs/two_anchor_s0
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from epistrap.api import read_run_csv

#: the halves plotted, in order (an episode's class: its observation half, its dynamics half,
#: or both; C1 episodes are "nominal")
HALVES = ["nominal", "mask", "delay 1", "delay 2-3", "gear <= 0.7", "gear > 0.7", "mass >= 1.6",
          "mass < 1.6", "friction", "mask + gear", "mask + delay"]  # fmt: skip


def half_of(observation: str, dynamics: str) -> str:
    """The class of one episode's draw (names as train_episodes.csv writes them); a mask with a
    dynamics half (randomize mode joint) is its own class, named by the dynamics kind."""
    kind, _, level = dynamics.partition(":")
    if observation.startswith("mask"):
        if kind == "none":
            return "mask"
        return "mask + " + {"action_delay": "delay"}.get(kind, kind)
    if kind == "action_delay":
        return "delay 1" if int(float(level)) <= 1 else "delay 2-3"
    if kind == "gear":
        return "gear <= 0.7" if float(level) <= 0.7 else "gear > 0.7"
    if kind == "mass":
        return "mass >= 1.6" if float(level) >= 1.6 else "mass < 1.6"
    if kind == "friction":
        return "friction"
    return "nominal" if observation == "none" and kind == "none" else "other"


def table(name: str, run_dir: Path, window: int, full_length: int) -> pd.DataFrame:
    eps = read_run_csv(run_dir, "train_episodes.csv")
    pairs = zip(eps.observation_stressor, eps.dynamics_stressor, strict=True)
    eps["half"] = [half_of(str(o), str(d)) for o, d in pairs]
    eps["window"] = (eps.frames // window + 1) * window  # the window's last frame
    eps["full"] = eps.length >= full_length
    g = eps.groupby(["window", "half"])
    out = g.agg(full_share=("full", "mean"), ret=("return", "mean"), episodes=("full", "size"))
    return out.reset_index().assign(run=name)


def plot(rows: pd.DataFrame, path: Path, min_episodes: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = rows[rows.episodes >= min_episodes]  # a window's last few episodes are noise
    halves = [h for h in HALVES if h in set(rows.half)]
    cols, nrows = 3, -(-len(halves) // 3)
    fig, axes = plt.subplots(nrows, cols, figsize=(12, 2.6 * nrows), sharex=True, sharey=True,
                             squeeze=False)  # fmt: skip
    # one colour per run in every panel: a run missing from a half must not shift the others'
    runs = list(dict.fromkeys(rows.run))
    colour = {run: f"C{i % 10}" for i, run in enumerate(runs)}
    for ax, half in zip(axes.flat, halves, strict=False):  # the grid may have spare panels
        for run, r in rows[rows.half == half].groupby("run", sort=False):
            ax.plot(r.window / 1e6, 100 * r.full_share, marker=".", label=run, color=colour[run])
        ax.set_title(half, fontsize=9)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(halves) :]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("frames (M)")
    for ax in axes[:, 0]:
        ax.set_ylabel("episodes without a fall (%)")
    handles = [plt.Line2D([], [], color=colour[r], marker=".", label=r) for r in runs]
    fig.legend(handles=handles, loc="lower right", fontsize=8, ncols=2)  # every run, once
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+", metavar="NAME=RUN_DIR")
    p.add_argument("--out", type=Path, required=True, help="folder for halves_in_training.csv/.png")
    p.add_argument("--window", type=int, default=1_000_000, help="frames per point")
    p.add_argument("--full-length", type=int, default=1000, help="steps of an episode with no fall")
    p.add_argument("--min-episodes", type=int, default=20, help="fewer in a window: not plotted")
    args = p.parse_args()
    bad = [r for r in args.runs if "=" not in r]
    if bad:
        raise SystemExit(f"halves_in_training.py: {bad[0]!r} is not NAME=RUN_DIR")
    try:
        rows = pd.concat(
            table(name, Path(run), args.window, args.full_length)
            for name, run in (r.split("=", 1) for r in args.runs)
        )
    except FileNotFoundError as e:  # a run that has not written its episodes yet
        raise SystemExit(f"halves_in_training.py: {e}") from None
    args.out.mkdir(parents=True, exist_ok=True)
    rows.to_csv(args.out / "halves_in_training.csv", index=False, float_format="%.4g")
    plot(rows, args.out / "halves_in_training.png", args.min_episodes)
    print(f"wrote {args.out / 'halves_in_training.csv'} and .png ({len(rows)} rows)")


if __name__ == "__main__":
    main()
