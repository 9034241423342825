"""Two analyses' across-seed aggregates side by side (#37: `epistrap study families` against the
committed tables the README cites): per family and metric both means, the difference, and
whether the new mean lies in the committed 95 % CI; the per-seed values beside.

    python benchmarks/seeds/compare_aggregates.py \
        benchmarks/results/seeds/families_paper_mj42 /work/runs/study_families/analysis/families \
        --metrics R_C1 R_C4 meaningful --out compare.md
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from epistrap.api import md_table

KEY = ["family", "metric"]


def compare(old_dir: Path, new_dir: Path, metrics: list[str]) -> pd.DataFrame:
    old = pd.read_csv(old_dir / "seed_aggregates.csv")
    new = pd.read_csv(new_dir / "seed_aggregates.csv")
    both = old.merge(new, on=KEY, suffixes=("_old", "_new"))
    if metrics:
        both = both[both.metric.isin(metrics)]
    lo, hi = both.mean_ci_low_old, both.mean_ci_high_old
    return pd.DataFrame({
        "family": both.family, "metric": both.metric,
        "seeds": both.seeds_new.astype(str),
        "committed": both.mean_old, "study": both.mean_new,
        "difference": both.mean_new - both.mean_old,
        "in committed CI": ((both.mean_new >= lo) & (both.mean_new <= hi)).where(lo.notna()),
        "per seed committed": both.per_seed_old.astype(str),
        "per seed study": both.per_seed_new.astype(str),
    })  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path, help="the committed analysis dir")
    ap.add_argument("new", type=Path, help="the new analysis dir")
    ap.add_argument("--metrics", nargs="*", default=["R_C1", "R_C4", "L4_frac", "meaningful"])
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    table = compare(args.old, args.new, args.metrics)
    cells = [["n/a" if v != v else f"{v:.4g}" if isinstance(v, float) else str(v) for v in row]
             for row in table.itertuples(index=False)]  # fmt: skip
    text = md_table(list(table.columns), cells)
    same = int((table.difference.abs() < 1e-9).sum())
    text += (f"\n\n{same} of {len(table)} (family, metric) means identical; "
             f"{int((table['in committed CI'] == True).sum())} inside the committed 95 % CI "  # noqa: E712
             f"(of {int(table['in committed CI'].notna().sum())} with one)\n")  # fmt: skip
    print(text)
    if args.out:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
