"""Issue #21's table from a `benchmarks/belief_agent/compare.sh` sweep dir: per agent variant and
condition, the mean return (95 % CI over configurations), falls, the share of steps DIS acted,
the belief's median time-to-identify (C3 / C4) and its gap over steps 0–50 after onset; the
configurations of every variant are the same.

    python benchmarks/belief_agent/table.py /work/runs/cmp_mild_s0 \
        --out benchmarks/results/belief_agent/mild_s0.md
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from epistrap.api import bootstrap_mean_ci, collect_sweep, md_table


def table(episodes: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for (agent, cond), g in episodes.groupby(["agent", "condition"], sort=False):
        per_cfg = g.groupby("configuration_id")["return"].mean()
        lo, hi = bootstrap_mean_ci(per_cfg.to_numpy(), n_boot=2000)
        tti = g["belief_time_to_identify"] if "belief_time_to_identify" in g else pd.Series()
        rows.append({
            "agent": agent, "condition": cond, "configs": len(per_cfg),
            "return": per_cfg.mean(), "ci_low": lo, "ci_high": hi, "fell": g["fell"].mean(),
            "dis_frac": g["dis_frac"].mean(),
            "tti_median": float(np.nanmedian(tti)) if tti.notna().any() else np.nan,
            "identified": float(tti.notna().mean()) if len(tti) else np.nan,
            "belief_gap_0_50": g.get("belief_gap_0_50", pd.Series(dtype=float)).mean(),
        })  # fmt: skip
    return pd.DataFrame(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", type=Path)
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args()
    eps = collect_sweep(a.sweep, exclude=a.sweep / "analysis", progress=False).episodes
    t = table(eps)
    fmt = lambda v, d=0: "—" if pd.isna(v) else f"{v:.{d}f}"  # noqa: E731
    rows = [[r.agent, r.condition, str(r.configs), f"{fmt(r['return'])} [{fmt(r.ci_low)}, "
             f"{fmt(r.ci_high)}]", fmt(r.fell, 2), fmt(r.dis_frac, 2), fmt(r.tti_median),
             fmt(r.identified, 2), fmt(r.belief_gap_0_50, 2)] for _, r in t.iterrows()]  # fmt: skip
    head = ["agent", "cond", "configs", "return [95 % CI]", "fell", "DIS share", "tti (median)",
            "identified", "belief gap 0–50"]  # fmt: skip
    cmd = f"python benchmarks/belief_agent/table.py {a.sweep} --out {a.out}"
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(f"```bash\n{cmd}\n```\n\n{md_table(head, rows)}\n")
    t.to_csv(a.out.with_suffix(".csv"), index=False)
    print(md_table(head, rows))


if __name__ == "__main__":
    main()
