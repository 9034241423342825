"""Regime-threshold calibration, paper App. B, as pure functions of post-onset κ samples.

Rule (App. B "Generalization to other domains", made exact):
- τ_low  = the smallest multiple of ``grid`` *strictly above* the ``q_low`` quantile of the
  baseline's (C1) post-onset κ ("set just above the 95th percentile").
- τ_high = the smallest multiple of ``grid`` strictly above the ``q_high`` quantile of the most
  demanding single stressor (the one of ``singles`` with the largest post-onset κ mean: "the upper
  tail of κ under the most demanding individual stressor"), and at least τ_low + grid.
Quantiles are numpy's default (linear interpolation). Grid arithmetic is rounded to 1e-9 so a
quantile that is itself a grid multiple (0.15 with grid 0.05) moves up one step (to 0.2).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from epistrap.contracts import REGIME_NAMES
from epistrap.regime.selector import select_regime
from epistrap.utils import EpistrapError


def grid_above(x: float, grid: float) -> float:
    """Smallest multiple of ``grid`` strictly greater than ``x``."""
    if grid <= 0:
        raise EpistrapError(f"calibration grid must be > 0, got {grid}")
    k = math.floor(round(x / grid, 9)) + 1
    return round(k * grid, 10)


def _samples(kappa_by_condition: Mapping[str, np.ndarray], cond: str) -> np.ndarray:
    if cond not in kappa_by_condition:
        raise EpistrapError(
            f"calibration needs kappa samples for condition {cond!r}, "
            f"have {sorted(kappa_by_condition)}"
        )
    x = np.asarray(kappa_by_condition[cond], dtype=np.float64).ravel()
    x = x[np.isfinite(x)]
    if x.size == 0:
        raise EpistrapError(f"calibration: no finite kappa samples for condition {cond!r}")
    return x


def calibrate_thresholds(
    kappa_by_condition: Mapping[str, np.ndarray],
    baseline: str = "C1",
    singles: Sequence[str] = ("C2", "C3"),
    q_low: float = 0.95,
    q_high: float = 0.95,
    grid: float = 0.05,
) -> dict[str, object]:
    """App. B steps 1-2 -> ``{"tau_low", "tau_high", "details"}`` (see module doc for the rule)."""
    for name, q in (("q_low", q_low), ("q_high", q_high)):
        if not 0 <= q <= 1:
            raise EpistrapError(f"calibration {name} must be in [0, 1], got {q}")
    base = _samples(kappa_by_condition, baseline)
    q_base = float(np.quantile(base, q_low))
    tau_low = grid_above(q_base, grid)
    present = [c for c in singles if c in kappa_by_condition]
    if not present:
        raise EpistrapError(
            f"calibration needs at least one single-stressor condition of {list(singles)}, "
            f"have {sorted(kappa_by_condition)}"
        )
    means = {c: float(_samples(kappa_by_condition, c).mean()) for c in present}
    demanding = max(present, key=lambda c: means[c])
    q_single = float(np.quantile(_samples(kappa_by_condition, demanding), q_high))
    tau_high = max(grid_above(q_single, grid), round(tau_low + grid, 10))
    details = {
        "baseline": baseline,
        "baseline_quantile": q_base,
        "q_low": q_low,
        "most_demanding_single": demanding,
        "single_means": means,
        "single_quantile": q_single,
        "q_high": q_high,
        "grid": grid,
        "tau_high_floored": tau_high > grid_above(q_single, grid),
    }
    return {"tau_low": tau_low, "tau_high": tau_high, "details": details}


def post_onset_table(
    kappa_by_condition: Mapping[str, np.ndarray], tau_low: float, tau_high: float
) -> pd.DataFrame:
    """App. B's table: per condition the post-onset κ mean, std, p95, n, the regime of the mean,
    and the fraction of samples in each regime."""
    rows = []
    for cond in sorted(kappa_by_condition):
        x = _samples(kappa_by_condition, cond)
        codes = np.asarray(select_regime(x, tau_low, tau_high))
        row = {
            "condition": cond,
            "kappa_mean": x.mean(),
            "kappa_std": x.std(),
            "kappa_p95": np.quantile(x, 0.95),
            "n": x.size,
            "regime": REGIME_NAMES[int(select_regime(float(x.mean()), tau_low, tau_high))],
        }
        for code, name in enumerate(REGIME_NAMES):
            row[f"frac_{name}"] = float((codes == code).mean())
        rows.append(row)
    return pd.DataFrame(rows)


def kappa_by_condition_from_trace(
    trace: pd.DataFrame, onset: int = 50, column: str = "kappa"
) -> dict[str, np.ndarray]:
    """Post-onset (``t >= onset``) κ samples per condition from a ``trace.csv``-shaped frame."""
    for col in ("condition", "t", column):
        if col not in trace.columns:
            raise EpistrapError(f"trace has no column {col!r}")
    post = trace[trace["t"] >= onset]
    return {str(c): g[column].to_numpy(dtype=np.float64) for c, g in post.groupby("condition")}
