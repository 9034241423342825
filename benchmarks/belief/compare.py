"""Side by side: several ``benchmarks/belief/measure.py`` outputs, one row per recipe and
condition, the issue's targets as columns (#20, docs/belief.md "alternatives").

    python benchmarks/belief/compare.py plain=benchmarks/results/belief/alternatives/plain \\
        shipped=benchmarks/results/belief/walker2d

Per recipe (``NAME=DIR``) and condition (C3; C4 averaged over the masks), over both agents and
the 9 dynamics halves of the paper and mild grids (``mass1_7`` / ``mass2_5`` left out): the mean
``acc50``, the share of halves with acc50 >= 0.9, mean ``gap_0_50`` and ``gap_200_end`` (over
halves that have rows there), the share of halves meeting gap <= 0.05 / <= 0.02, mean
``coverage90`` and the share of halves in [0.85, 0.95].
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
from measure import DYNAMICS, EXTRA  # the grid measure.py runs, minus its extras (same dir)

GRID = [d for d in DYNAMICS if d not in EXTRA]


def rows(name: str, df: pd.DataFrame) -> list[dict]:
    out = []
    df = df[df.dynamics.isin(GRID)]
    for cond, g in df.groupby("condition"):
        g = g.groupby(["agent", "dynamics"])[["acc50", "gap_0_50", "gap_200_end", "coverage90"]]
        g = g.mean()
        share = lambda m, ok: float(ok[m.notna()].mean()) if m.notna().any() else np.nan  # noqa: E731
        out.append(
            {
                "recipe": name,
                "condition": cond,
                "halves": len(g),
                "acc50": g.acc50.mean(),
                "acc50>=0.9": share(g.acc50, g.acc50 >= 0.9),
                "gap_0_50": g.gap_0_50.mean(),
                "gap_0_50<=0.05": share(g.gap_0_50, g.gap_0_50 <= 0.05),
                "gap_200_end": g.gap_200_end.mean(),
                "gap_200<=0.02": share(g.gap_200_end, g.gap_200_end <= 0.02),
                "coverage90": g.coverage90.mean(),
                "cov_in_85_95": share(g.coverage90, g.coverage90.between(0.85, 0.95)),
            }
        )
    return out


def main(argv=None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    table = []
    for arg in argv:
        name, _, d = arg.partition("=")
        table += rows(name, pd.read_csv(Path(d) / "metrics.csv"))
    df = pd.DataFrame(table)
    head = "| " + " | ".join(df.columns) + " |\n|" + "|".join("---" for _ in df.columns) + "|"
    fmt = lambda v: f"{v:.3g}" if isinstance(v, float) else str(v)  # noqa: E731
    print("\n".join([head, *("| " + " | ".join(fmt(v) for v in r) + " |" for r in df.values)]))


if __name__ == "__main__":
    main()
