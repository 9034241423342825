"""summary.md's across-training-seeds section (issue #23; Agarwal et al. 2021): the tables that
:func:`epistrap.analysis.seeds.seed_tables` computes, as Markdown."""

from __future__ import annotations

import numpy as np
import pandas as pd

from epistrap.analysis.report_format import md_table, num, pct


def _seed_cell(x: float, kind: str) -> str:
    return {"share": pct(x, 1), "flag": pct(x, 1), "return": num(x, 0)}.get(kind, num(x, 2))


def seed_markdown(
    aggregates: pd.DataFrame, poi: pd.DataFrame, n_boot: int, seed: int, metrics: dict
) -> list[str]:
    """summary.md section of :func:`epistrap.analysis.seeds.seed_tables`: per family and
    metric the per-seed values, mean [95 % CI], seed SD and IQM [95 % CI], then the probability
    of improvement of every pair of families (Agarwal et al. 2021). ``metrics``:
    :data:`epistrap.analysis.seeds.METRICS` (passed in: seeds computes, this module renders)."""
    METRICS = metrics  # noqa: N806

    def fmt(metric: str, x: float) -> str:
        return _seed_cell(x, METRICS.get(metric, (None, metric, True, "prob"))[3])

    def ci(r, metric: str, key: str) -> str:
        lo, hi = r[f"{key}_ci_low"], r[f"{key}_ci_high"]
        if not (np.isfinite(lo) and np.isfinite(hi)):
            return fmt(metric, r[key])
        return f"{fmt(metric, r[key])} [{fmt(metric, lo)}, {fmt(metric, hi)}]"

    rows = []
    for r in aggregates.to_dict("records"):
        m = r["metric"]
        per_seed = str(r["per_seed"]).split(";") if isinstance(r["per_seed"], str) else []
        seeds = str(r["seeds"]).split(";") if isinstance(r["seeds"], str) else []
        cells = [f"{s}: {fmt(m, float(v))}" for s, v in zip(seeds, per_seed, strict=False)]
        label = METRICS.get(m, (None, m))[1]
        rows.append(
            [r["family"], label, str(r["n_seeds"]), ", ".join(cells) or "n/a"]
            + [ci(r, m, "mean"), fmt(m, r["sd"]), ci(r, m, "iqm")]
        )
    multi = aggregates.loc[aggregates["n_seeds"] >= 2, "family"].unique()
    out = [
        "## Across training seeds (issue #23; Agarwal et al. 2021)",
        "",
        f"Families with 2 or more training seeds: {', '.join(f'`{f}`' for f in multi)}. "
        "Per seed: the mean over its configurations; mean and SD across seeds; IQM: 25 % "
        "trimmed mean of all (seed, configuration) scores. 95 % CIs: percentile, stratified "
        "by family, resampling seeds and then configurations within each drawn seed "
        f"({n_boot} resamples, seed {seed}); none for a single seed. Files: "
        "`seed_aggregates.csv`, `seed_values.csv`, `probability_of_improvement.csv`.",
        "",
        md_table(
            ["family", "metric", "seeds", "per seed", "mean [95 % CI]", "seed SD", "IQM [95 % CI]"],
            rows,
        ),
        "",
    ]
    return out + _poi_markdown(poi, metrics)


def _poi_markdown(poi: pd.DataFrame, METRICS: dict) -> list[str]:  # noqa: N803
    rows = []
    for r in poi.to_dict("records"):
        lo, hi = r["ci_low"], r["ci_high"]
        band = f" [{num(lo)}, {num(hi)}]" if np.isfinite(lo) and np.isfinite(hi) else ""
        rows.append(
            [
                f"{r['family_x']} vs {r['family_y']}",
                METRICS.get(r["metric"], (None, r["metric"]))[1],
                "higher" if r["higher_is_better"] else "lower",
                f"{r['n_seeds_x']} / {r['n_seeds_y']}",
                str(r["n_configurations"]),
                num(r["p_improvement"]) + band,
            ]
        )
    if not rows:
        return []
    return [
        "### Probability of improvement",
        "",
        "P(X better than Y): per configuration, the share of (seed of X, seed of Y) pairs where "
        "X scores better (ties 1/2), averaged over the configurations both have; 0.5 = no "
        "difference. CI: seeds of X and Y resampled independently (2 or more seeds each).",
        "",
        md_table(
            ["X vs Y", "metric", "better", "seeds X / Y", "configs", "P(X better) [95 % CI]"], rows
        ),
        "",
    ]
