"""The ``halves`` checkpoint-selection rule (#36): a kept checkpoint's worst single stressor half
of the paper grid, on validation episode seeds.

Why: a randomised run's halves see-saw as it trains — one seed of design 6j walked every
half at 11M frames with 22 % C3 falls and, widened on to 20M, walked gear x0.6 without a fall and
fell in every 2- and 3-step-delay episode (59 % C3 falls). The default ``rule``
(:func:`epistrap.ship.choose`) scores one combined configuration, which cannot see that. Here
each checkpoint is evaluated on C1 and on each of the paper grid's eleven single halves (C2 of
every mask, C3 of every dynamics half: :data:`PAIRS` covers each once in six configurations),
``episodes`` paired episodes each, on the validation seed (the paper grid is scored on seeds
0-3); its score is the lowest mean return over the halves (a fall ends an episode, so falls
count), and :func:`epistrap.ship.choose` picks the best score among checkpoints with
R_C1 >= ``min_r_c1`` (ties: fewer frames). ``selection.csv`` keeps every half's return and falls.
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from epistrap.ship import VALIDATION_SEED, _compose, score_overrides

#: (observation half, dynamics half) per validation configuration: every mask of the paper grid
#: once in C2 and every dynamics half once in C3 (conf/sweep/paper.yaml), in six evaluations
PAIRS = [("mask1", "delay1"), ("mask2", "delay2"), ("mask3", "delay3"), ("mask4", "gear0_6"),
         ("mask6", "mass1_5"), ("mask3", "mass2_0")]  # fmt: skip
EPISODES = 8


def _episodes(path: Path, seed: int, episodes: int, overrides: Sequence[str],
              pairs) -> pd.DataFrame:  # fmt: skip
    """Every pair's episodes (C1-C3) in one lockstep rollout (C1 is the same paired episodes in
    every configuration, so it is simulated once), each named by the half it tests."""
    from epistrap.evaluate_batch import evaluate_batch

    frames = []
    with tempfile.TemporaryDirectory(prefix="epistrap-halves-") as d:
        # ship's validation overrides (+stressor=combined, C1-C3, seed, episodes), one pair's halves
        configs = [_compose("evaluate", Path(path), score_overrides(
            seed, episodes, [f"+observation={o}", f"+dynamics={dy}", *overrides]))
            for o, dy in pairs]  # fmt: skip
        items = [(cfg, Path(d) / str(i)) for i, cfg in enumerate(configs)]
        for (_, run_dir), result, (o, dy) in zip(items, evaluate_batch(items), pairs, strict=True):
            if isinstance(result, BaseException):
                raise result
            eps = pd.read_csv(run_dir / "episodes.csv")
            half = {"C1": "nominal", "C2": o, "C3": dy}
            frames.append(pd.DataFrame({"half": eps.condition.map(half), "return": eps["return"],
                                        "fell": eps.fell.astype(float)}))  # fmt: skip
    return pd.concat(frames)


def score_halves(path: Path, seed: int = VALIDATION_SEED, episodes: int = EPISODES,
                 overrides: Sequence[str] = (), pairs=PAIRS) -> dict:  # fmt: skip
    """One checkpoint's row: frames, R_C1 and fell_C1 (over every configuration's C1), the
    return and fall rate of each half (``R_mask3``, ``fell_gear0_6``...), the worst half and
    the score (its return)."""
    from epistrap.policy.checkpoint import load_checkpoint

    eps = _episodes(path, seed, episodes, overrides, pairs)
    by = eps.groupby("half", sort=False).mean()
    halves = by.drop(index="nominal")
    worst = str(halves["return"].idxmin())
    return {"checkpoint": str(path), "frames": int(load_checkpoint(path)["frames"]),
            "R_C1": float(by.loc["nominal", "return"]),
            "fell_C1": float(by.loc["nominal", "fell"]),
            **{f"R_{h}": float(r) for h, r in halves["return"].items()},
            **{f"fell_{h}": float(f) for h, f in halves["fell"].items()},
            "worst_half": worst, "score": float(halves.loc[worst, "return"])}  # fmt: skip


def score_candidates_halves(checkpoints: Sequence[Path], seed: int = VALIDATION_SEED,
                            episodes: int = EPISODES, overrides: Sequence[str] = (),
                            pairs=PAIRS) -> pd.DataFrame:  # fmt: skip
    """:func:`score_halves` of each checkpoint, one row each, by frames."""
    rows = [score_halves(p, seed, episodes, overrides, pairs) for p in checkpoints]
    return pd.DataFrame(rows).sort_values("frames", kind="stable")
