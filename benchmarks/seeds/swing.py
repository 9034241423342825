"""The checkpoint swing across training seeds, and what each remedy leaves of it (issue #23).

    python benchmarks/seeds/swing.py RUN_DIR[=SELECTION_CSV] ... --out OUT_STEM

For every run (a training seed, with ``agent.keep_checkpoints=true``) four ways to pick its
policy: the last checkpoint, the committed selection rule (``epistrap ship --select``: max
min(R_C2, R_C3) among validation R_C1 >= 3000, seed 1000), and the weight average of the last
3 and last 5 kept checkpoints. Each pick is then scored on the *report* episode seeds (seed 0,
10 episodes, C1-C3: what the README's tables use; C4 is never looked at). Writes OUT.csv (one
row per run x method) and OUT.md (per method: mean and SD across runs of R_C1 and
min(R_C2, R_C3), the swing a user is left with).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

from epistrap.api import (
    choose,
    find_candidates,
    md_table,
    score_candidates,
    score_checkpoint,
    write_average,
)

REPORT_SEED = 0


def picks(run: Path, min_r_c1: float, progress: bool, selection: Path | None) -> dict[str, Path]:
    """method -> checkpoint path of one run (``selection``: a validation table already scored,
    e.g. the ``selection.csv`` that ``epistrap ship --select`` shipped, instead of rescoring)."""
    if selection is not None:
        table = pd.read_csv(selection).drop(columns=["eligible", "chosen"], errors="ignore")
        table = table[table.checkpoint.map(lambda c: Path(c).name.startswith("frames_"))]
    else:
        cands = [c for c in find_candidates(run) if c.name.startswith("frames_")]
        table = score_candidates(cands, progress=progress)
    try:
        _, row = choose(table, min_r_c1)
        rule = Path(row.checkpoint)
    except Exception as e:  # no candidate reaches the bar: say so, keep the others
        print(f"{run}: selection rule: {e}", file=sys.stderr)
        rule = None
    out = {"last": run / "checkpoint.pt", "rule": rule}
    out.update({f"average_last{k}": write_average(run, k) for k in (3, 5)})
    return {k: v for k, v in out.items() if v is not None}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", help="RUN_DIR or RUN_DIR=SELECTION_CSV (already scored)")
    ap.add_argument("--min-r-c1", type=float, default=3000.0)
    ap.add_argument("--out", required=True)
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    for spec in args.runs:
        run, _, sel = str(spec).partition("=")
        run = Path(run)
        found = picks(run, args.min_r_c1, not args.no_progress, Path(sel) if sel else None)
        for method, path in found.items():
            r = score_checkpoint(path, seed=REPORT_SEED)
            rows.append({"run": str(run), "method": method, **r})
    df = pd.DataFrame(rows)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(out.with_suffix(".csv"), index=False)
    agg = df.groupby("method").agg(runs=("run", "nunique"), r_c1=("R_C1", "mean"),
                                   r_c1_sd=("R_C1", "std"), score=("score", "mean"),
                                   score_sd=("score", "std"))  # fmt: skip
    table = md_table(
        ["method", "runs", "R_C1 mean", "R_C1 SD", "min(R_C2,R_C3) mean", "SD"],
        [[m, str(int(r.runs)), f"{r.r_c1:.0f}", f"{r.r_c1_sd:.0f}", f"{r.score:.0f}",
          f"{r.score_sd:.0f}"] for m, r in agg.iterrows()],
    )  # fmt: skip
    cmd = " ".join(["python", "benchmarks/seeds/swing.py", *(argv or sys.argv[1:])])
    out.with_suffix(".md").write_text(f"`{cmd}`\n\n{table}\n")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
