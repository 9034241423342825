"""Falls and return per agent, condition and stressor half of a sweep dir (the job dirs'
episodes.csv): which single half breaks which agent (#36).

    python benchmarks/learners/falls_by_half.py SWEEP_DIR --out falls_by_half.csv
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd


def table(sweep_dir: Path) -> pd.DataFrame:
    eps = pd.concat(pd.read_csv(f) for f in sorted(Path(sweep_dir).rglob("episodes.csv")))
    rows = []
    for cond, half in (("C2", "observation_stressor"), ("C3", "dynamics_stressor")):
        g = eps[eps.condition == cond].groupby(["agent", half])
        t = g.agg(fell=("fell", "mean"), ret=("return", "mean"), episodes=("fell", "size"))
        rows.append(t.reset_index().rename(columns={half: "half"}).assign(condition=cond))
    return pd.concat(rows, ignore_index=True)[["agent", "condition", "half", "fell", "ret",
                                                "episodes"]]  # fmt: skip


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("sweep_dir", type=Path)
    p.add_argument("--out", type=Path, required=True)
    a = p.parse_args()
    t = table(a.sweep_dir)
    t.to_csv(a.out, index=False)
    print(t.pivot_table(index=["condition", "half"], columns="agent", values="fell").round(2))


if __name__ == "__main__":
    main()
