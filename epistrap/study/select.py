"""The select stage of a study: which checkpoint of a training run its sweeps evaluate
(``python -m epistrap.study.select RUN_DIR OUT_DIR RULE [MIN_R_C1]``; ``selected.json`` in OUT_DIR).

``last``: the run's final ``checkpoint.pt``. ``rule``: ``epistrap ship``'s committed selection
rule (:func:`epistrap.ship.choose`) over the checkpoints the run kept, scored on validation seeds;
``halves``: the same choice by each checkpoint's worst single half of the paper grid
(:mod:`epistrap.select_halves`). The scored table goes to ``selection.csv``. ``MIN_R_C1`` (the
recipe's ``min_r_c1``) is the rules' bar on validation R_C1, ship's 3,000 when left out.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from epistrap.utils import EpistrapError, atomic_write_csv, atomic_write_text


def select(run_dir: Path, out: Path, rule: str, min_r_c1: float | None = None) -> dict:
    run_dir, out = Path(run_dir), Path(out)
    last = run_dir / "checkpoint.pt"
    if not last.is_file():
        raise EpistrapError(f"select: {run_dir} has no checkpoint.pt")
    if rule == "last":
        chosen = {"checkpoint": str(last.resolve()), "rule": "last"}
    else:
        from epistrap.ship import (
            MIN_R_C1,
            choose,
            distinct_files,
            find_candidates,
            score_candidates,
        )

        # checkpoint.pt, a copy of the last kept one, scored once (half a minute under halves)
        candidates = distinct_files(find_candidates(run_dir))
        if rule == "halves":
            from epistrap.select_halves import score_candidates_halves

            table = score_candidates_halves(candidates)
        else:
            table = score_candidates(candidates, progress=False)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_csv(table, out / "selection.csv")  # kept when no candidate is eligible
        bar = MIN_R_C1 if min_r_c1 is None else float(min_r_c1)
        table, row = choose(table, bar)
        atomic_write_csv(table, out / "selection.csv")
        chosen = {"checkpoint": str(Path(row.checkpoint).resolve()), "rule": rule, "min_r_c1": bar,
                  "frames": int(row.frames), "score": float(row.score)}  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "selected.json", json.dumps(chosen, indent=2) + "\n")
    return chosen


def _bar(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise EpistrapError(f"select: min_r_c1={text!r} is not a number") from None


def main(argv: list[str]) -> None:
    run_dir, out, rule, *bar = argv
    try:
        chosen = select(Path(run_dir), Path(out), rule, _bar(bar[0]) if bar else None)
    except EpistrapError as e:
        print(f"epistrap: error: {e}", file=sys.stderr)
        raise SystemExit(2) from None
    print(f"selected {chosen['checkpoint']}")


if __name__ == "__main__":
    main(sys.argv[1:])
