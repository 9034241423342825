"""Uncertainty for the super-additivity numbers (paper Sec. 1.2, Figure 2 note).

- :func:`bootstrap_mean_ci`: 95 % CI of a mean by ``scipy.stats.bootstrap`` (BCa, falling back
  to percentile when BCa is undefined). Resampling the per-episode synergies
  ``S_e = R2_e + R3_e - R1_e - R4_e`` *is* paired resampling of episodes: an episode carries all
  four of its returns. NaN for n < 2; a point interval when every value is equal.
- :func:`sign_flip_pvalue`: paired sign-flip permutation test of ``mean(S_e) != 0``, two-sided.
  Under H0 each S_e is symmetric about 0, so every sign pattern is equally likely. Exact
  enumeration of all 2^n patterns for n <= ``EXACT_MAX_N`` (p = share of patterns with
  ``|sum| >= |observed sum|``, the identity included, so p >= 2 / 2^n); otherwise Monte Carlo
  with ``n_perm`` random patterns and p = (1 + hits) / (1 + n_perm) (Phipson & Smyth 2010).
- :func:`anova_interaction_p`: two-way ANOVA ``return ~ C(po) * C(dyn)`` (statsmodels OLS;
  po = condition in {C2, C4}, dyn = condition in {C3, C4}); p of the ``po:dyn`` term, the
  paper's "C4 interaction effect". Episodes are treated as independent here (the sign-flip test
  is the paired one).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
import pandas as pd

EXACT_MAX_N = 16
N_PERMUTATIONS = 10_000


def bootstrap_mean_ci(
    x: Sequence[float],
    n_boot: int = 2000,
    rng: np.random.Generator | None = None,
    confidence: float = 0.95,
) -> tuple[float, float]:
    """Bootstrap CI of ``mean(x)`` ignoring NaNs; ``(nan, nan)`` when fewer than 2 values."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size < 2:
        return float("nan"), float("nan")
    if np.ptp(x) == 0.0:  # every resample has the same mean
        return float(x[0]), float(x[0])
    from scipy import stats

    rng = rng if rng is not None else np.random.default_rng(0)
    ci = None
    for method in ("BCa", "percentile"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = stats.bootstrap(
                (x,),
                np.mean,
                n_resamples=n_boot,
                confidence_level=confidence,
                method=method,
                vectorized=True,
                rng=rng,
            )
        ci = res.confidence_interval
        if np.isfinite(ci.low) and np.isfinite(ci.high):
            break
    return float(ci.low), float(ci.high)


def sign_flip_pvalue(
    d: Sequence[float],
    n_perm: int = N_PERMUTATIONS,
    rng: np.random.Generator | None = None,
    exact_max_n: int = EXACT_MAX_N,
) -> float:
    """Two-sided paired sign-flip test of ``mean(d) != 0`` (see module docstring)."""
    d = np.asarray(d, dtype=float)
    d = d[np.isfinite(d)]
    n = d.size
    if n == 0:
        return float("nan")
    observed = abs(d.sum())
    tol = 1e-9 * max(1.0, float(np.abs(d).sum()))  # count float ties as "as extreme"
    if n <= exact_max_n:
        patterns = (np.arange(2**n)[:, None] >> np.arange(n)) & 1
        sums = (1 - 2 * patterns) @ d
        return float(np.mean(np.abs(sums) >= observed - tol))
    rng = rng if rng is not None else np.random.default_rng(0)
    hits = 0
    for start in range(0, n_perm, 2000):  # chunks keep memory flat for long sweeps
        k = min(2000, n_perm - start)
        signs = rng.choice(np.array([-1.0, 1.0]), size=(k, n))
        hits += int(np.sum(np.abs(signs @ d) >= observed - tol))
    return float((1 + hits) / (1 + n_perm))


def anova_interaction_p(long: pd.DataFrame, block: str | None = None) -> float:
    """p of the ``C(po):C(dyn)`` term of ``return ~ C(po) * C(dyn)`` (+ ``C(block)`` if given).

    ``long`` has columns ``condition`` (C1..C4) and ``return`` (+ ``block``). NaN when there are
    no residual degrees of freedom; 0 when the residuals vanish but the interaction does not.
    """
    df = pd.DataFrame(
        {
            "y": pd.to_numeric(long["return"], errors="coerce"),
            "po": long["condition"].isin(["C2", "C4"]).astype(int),
            "dyn": long["condition"].isin(["C3", "C4"]).astype(int),
        }
    )
    formula = "y ~ C(po) * C(dyn)"
    if block is not None and long[block].nunique() > 1:
        df["blk"] = long[block].astype(str).to_numpy()
        formula += " + C(blk)"
    df = df.dropna()
    if df.groupby(["po", "dyn"]).size().size < 4:
        return float("nan")
    import statsmodels.formula.api as smf
    from statsmodels.stats.anova import anova_lm

    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        model = smf.ols(formula, data=df).fit()
        if model.df_resid <= 0:
            return float("nan")
        table = anova_lm(model, typ=2)
    ss_int = float(table.loc["C(po):C(dyn)", "sum_sq"])
    scale = max(1.0, float(np.sum((df["y"] - df["y"].mean()) ** 2)))
    if model.ssr <= 1e-20 * scale:  # exact fit: F is infinite or 0/0
        return 0.0 if ss_int > 1e-12 * scale else float("nan")
    return float(table.loc["C(po):C(dyn)", "PR(>F)"])
