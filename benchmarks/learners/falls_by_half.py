"""Falls and return per agent, condition and stressor half of one or more sweep dirs (the job
dirs' episodes.csv): which single half breaks which agent (#36); with ``--conditions CSV`` also
return and falls per agent and condition (C1-C4).

    python benchmarks/learners/falls_by_half.py SWEEP_DIR [SWEEP_DIR ...] --out falls_by_half.csv
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd


def episodes(sweep_dirs: list[Path]) -> pd.DataFrame:
    return pd.concat(
        pd.read_csv(f) for d in sweep_dirs for f in sorted(Path(d).rglob("episodes.csv"))
    )


def by_condition(eps: pd.DataFrame) -> pd.DataFrame:
    g = eps.groupby(["agent", "condition"])
    return g.agg(
        ret=("return", "mean"), fell=("fell", "mean"), episodes=("fell", "size")
    ).reset_index()


def table(eps: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for cond, half in (("C2", "observation_stressor"), ("C3", "dynamics_stressor")):
        g = eps[eps.condition == cond].groupby(["agent", half])
        t = g.agg(fell=("fell", "mean"), ret=("return", "mean"), episodes=("fell", "size"))
        rows.append(t.reset_index().rename(columns={half: "half"}).assign(condition=cond))
    return pd.concat(rows, ignore_index=True)[["agent", "condition", "half", "fell", "ret",
                                                "episodes"]]  # fmt: skip


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("sweep_dir", type=Path, nargs="+")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--conditions", type=Path, help="also write return and falls per condition")
    a = p.parse_args()
    eps = episodes(a.sweep_dir)
    t = table(eps)
    if a.conditions:
        c = by_condition(eps)
        c.to_csv(a.conditions, index=False)
        print(c.pivot_table(index="agent", columns="condition", values=["ret", "fell"]).round(2))
    t.to_csv(a.out, index=False)
    print(t.pivot_table(index=["condition", "half"], columns="agent", values="fell").round(2))


if __name__ == "__main__":
    main()
