"""Post-onset κ by condition (paper Figure 2B).

κ mean: the mean over episodes of ``kappa_mean_post_onset`` (episodes.csv; all episodes of the
usable configurations, not only the paired ones; NaN values dropped), with a bootstrap 95 % CI
over episodes. Across configurations the episodes are pooled (each configuration weighs by its
episode count). Regime occupancy: share of traced steps with ``t >= onset`` (the job's
summary.json onset) labelled low / transition / high in trace.csv; labels other than those three
count in the denominator only.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from epistrap.analysis.effects import META_COLUMNS, config_rng
from epistrap.analysis.stats import bootstrap_mean_ci
from epistrap.contracts import CONDITIONS
from epistrap.contracts import REGIME_NAMES as REGIMES

#: the paper's post-onset means for the representative Walker2d configuration (Figure 2 caption)
PAPER_KAPPA = {"C1": 0.036, "C2": 0.089, "C3": 0.332, "C4": 0.496}
KAPPA_COLUMNS = [
    "condition",
    "n_configurations",
    "n_episodes",
    "kappa_mean",
    "kappa_ci_low",
    "kappa_ci_high",
    "n_trace_steps",
    "occupancy_low",
    "occupancy_transition",
    "occupancy_high",
]


def _occupancy(regimes: pd.Series) -> dict:
    n = int(regimes.size)
    out = {"n_trace_steps": n}
    for r in REGIMES:
        out[f"occupancy_{r}"] = float((regimes == r).mean()) if n else float("nan")
    return out


def _kappa_row(ep: pd.DataFrame, post: pd.DataFrame, n_boot: int, rng) -> dict:
    k = ep["kappa_mean_post_onset"].dropna().to_numpy(dtype=float)
    lo, hi = bootstrap_mean_ci(k, n_boot, rng)
    row = dict(
        n_configurations=int(ep["configuration_id"].nunique()),
        n_episodes=int(k.size),
        kappa_mean=float(k.mean()) if k.size else float("nan"),
        kappa_ci_low=lo,
        kappa_ci_high=hi,
    )
    row.update(_occupancy(post["regime"]))
    return row


def post_onset_trace(trace: pd.DataFrame) -> pd.DataFrame:
    """Trace rows at or after their configuration's onset."""
    if trace.empty:
        return trace
    return trace[trace["t"] >= trace["onset"]]


def kappa_tables(
    episodes: pd.DataFrame, trace: pd.DataFrame, n_boot: int = 2000, seed: int = 0
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(by_condition, by_configuration); the first also has the paper's means beside ours."""
    post = post_onset_trace(trace)
    by_cond = []
    for cond in CONDITIONS:
        row = dict(condition=cond)
        row.update(
            _kappa_row(
                episodes[episodes["condition"] == cond],
                post[post["condition"] == cond],
                n_boot,
                config_rng(seed, cond),
            )
        )
        row["paper_kappa_mean"] = PAPER_KAPPA[cond]
        by_cond.append(row)
    by_cfg = []
    meta = episodes.groupby("configuration_id", sort=True).first().reset_index()
    for _, m in meta.iterrows():
        cid = m["configuration_id"]
        ep_c = episodes[episodes["configuration_id"] == cid]
        tr_c = post[post["configuration_id"] == cid] if len(post) else post
        for cond in CONDITIONS:
            row = {c: m[c] for c in META_COLUMNS}
            row["condition"] = cond
            row.update(
                _kappa_row(
                    ep_c[ep_c["condition"] == cond],
                    tr_c[tr_c["condition"] == cond] if len(tr_c) else tr_c,
                    n_boot,
                    config_rng(seed, f"{cid}/{cond}"),
                )
            )
            by_cfg.append(row)
    return (
        pd.DataFrame(by_cond, columns=KAPPA_COLUMNS + ["paper_kappa_mean"]),
        pd.DataFrame(by_cfg, columns=META_COLUMNS + KAPPA_COLUMNS),
    )


def pooled_kappa(by_configuration: pd.DataFrame, ids) -> dict:
    """Episode-weighted κ mean per condition over the given configurations (e.g. the
    representative case's seeds)."""
    sub = by_configuration[
        by_configuration["configuration_id"].isin(ids) & (by_configuration["n_episodes"] > 0)
    ]
    out = {}
    for cond, g in sub.groupby("condition"):
        w = g["n_episodes"].to_numpy(dtype=float)
        out[cond] = float(np.average(g["kappa_mean"], weights=w)) if w.sum() else float("nan")
    return out
