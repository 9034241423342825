"""Pick one checkpoint of a training run on *validation* episodes, never on the reported ones.

A PPO run's greedy policy swings from checkpoint to checkpoint (one 1-step-delay loss went
31 % -> 70 % between two checkpoints 100k frames apart), so the last checkpoint is a draw.
This scores every saved checkpoint on the representative configuration (``+stressor=combined``)
with episode seeds from ``--seed`` (default 1000; the README's tables use seed 0), under
C1-C3 only: the score is the worse single-half return, min(R_C2, R_C3), so selection rewards
robustness to each stressor alone and strength (both are returns, not losses) and never sees C4,
the compound outcome the thesis is about.

    python benchmarks/select_checkpoint.py CKPT [CKPT ...] \
        --out benchmarks/results/RUN/selection.csv

Writes one row per checkpoint (frames, R_C1..R_C3, losses, score) and prints the best. A thin
wrapper over epistrap/ship.py (score_checkpoint / score_candidates): `epistrap ship RUN_DIR NAME
--select` applies the whole rule (the R_C1 bar too) and ships the pick.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
warnings.filterwarnings("ignore")


def score_checkpoint(path: Path, seed: int, episodes: int) -> dict:
    """:func:`epistrap.ship.score_checkpoint` (``epistrap ship --select`` uses it too)."""
    from epistrap.api import score_checkpoint as score

    return score(path, seed, episodes)


def main(argv=None) -> int:
    from epistrap.api import EpistrapError, atomic_write_csv, score_candidates

    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("checkpoints", nargs="+", type=Path, help="checkpoint.pt files of one run")
    ap.add_argument(
        "--seed", type=int, default=1000, help="validation episode seeds (not the reported 0)"
    )
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--out", type=Path, required=True, help="CSV, one row per checkpoint")
    args = ap.parse_args(argv)
    missing = [str(p) for p in args.checkpoints if not p.is_file()]
    if missing:
        print(f"select_checkpoint: no such checkpoint: {missing[0]}", file=sys.stderr)
        return 2
    try:
        df = score_candidates(args.checkpoints, args.seed, args.episodes)
    except EpistrapError as e:
        print(f"select_checkpoint: {e}", file=sys.stderr)
        return 2
    atomic_write_csv(df, args.out)
    best = df.loc[df.score.idxmax()]
    print(df.drop(columns="checkpoint").round(3).to_string(index=False))
    print(
        f"best (max min(R_C2, R_C3) on seed {args.seed}): {best.checkpoint}  frames {best.frames}  "
        f"R_C1 {best.R_C1:.0f}  loss C2 {best.loss_C2:.0%}  loss C3 {best.loss_C3:.0%}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
