"""Rank (masked set, dynamics shift) pairs by how much the mask confuses the belief about *which*
dynamics kind changed: the shipped belief's attribution accuracy 50 steps after onset in C3 (the
shift alone) minus that in C4 (shift + mask), mean over the nominal and robust_single agents,
from `benchmarks/belief/measure.py`'s metrics.csv. The ambiguity suite (conf/suite/ambiguity/)
is the top of this table, one pair per masked set and dynamics kind.

    python benchmarks/suites/ambiguity_choice.py \
        --metrics benchmarks/results/belief/walker2d/metrics.csv \
        --out benchmarks/results/suites/ambiguity_choice.md
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from epistrap.api import md_table


def rank_pairs(metrics: pd.DataFrame) -> pd.DataFrame:
    """One row per (observation, dynamics): acc50 in C3 and C4 and the drop, largest first."""
    c3 = metrics[metrics.condition == "C3"].set_index(["agent", "dynamics"])["acc50"]
    c4 = metrics[metrics.condition == "C4"].copy()
    c4["acc50_C3"] = [c3.get((a, d)) for a, d in zip(c4.agent, c4.dynamics, strict=True)]
    c4["attribution_drop"] = c4["acc50_C3"] - c4["acc50"]
    cols = ["acc50_C3", "acc50", "attribution_drop", "identified", "tti_median"]
    out = c4.groupby(["observation", "dynamics"])[cols].mean().reset_index()
    out = out.rename(columns={"acc50": "acc50_C4", "identified": "identified_C4"})
    return out.sort_values("attribution_drop", ascending=False, kind="stable")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--metrics", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--top", type=int, default=12)
    a = ap.parse_args()
    top = rank_pairs(pd.read_csv(a.metrics)).head(a.top)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    text = [
        "# Ambiguity: which masks make the belief misattribute the dynamics shift",
        "",
        "```bash",
        f"python benchmarks/suites/ambiguity_choice.py --metrics {a.metrics} --out {a.out}",
        "```",
        "",
        "acc50: share of episodes whose most probable dynamics kind 50 steps after onset is the",
        "true one (mean of the nominal and robust_single agents, 8 paired episodes each).",
        "",
        md_table(
            list(top.columns),
            [
                [f"{v:.3g}" if isinstance(v, float) else str(v) for v in row]
                for row in top.itertuples(index=False)
            ],
        ),
        "",
    ]
    a.out.write_text("\n".join(text))
    print(a.out)


if __name__ == "__main__":
    main()
