"""analysis/stats.py against references computed another way: scipy's bootstrap with the same
draws, exact enumeration in rational arithmetic, a numpy least-squares F test (#13: these are the
tests the mutation score of the module is measured with)."""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from epistrap.analysis import stats as st
from epistrap.analysis.stats import anova_interaction_p, bootstrap_mean_ci, sign_flip_pvalue


def _scipy_ci(x, n_resamples=2000, seed=0, method="BCa", confidence=0.95):
    ci = stats.bootstrap(
        (np.asarray(x, float),),
        np.mean,
        n_resamples=n_resamples,
        method=method,
        confidence_level=confidence,
        vectorized=True,
        rng=np.random.default_rng(seed),
    )
    return ci.confidence_interval.low, ci.confidence_interval.high


X = np.random.default_rng(11).gamma(2.0, 3.0, size=30)  # skewed: BCa and percentile differ


def test_bootstrap_defaults_are_2000_bca_resamples_at_95_percent_from_seed_0():
    assert bootstrap_mean_ci(X) == _scipy_ci(X)  # bit-identical: same draws, same method
    assert bootstrap_mean_ci(X) != _scipy_ci(X, method="percentile")
    assert bootstrap_mean_ci(
        X, n_boot=500, rng=np.random.default_rng(4), confidence=0.5
    ) == _scipy_ci(X, 500, seed=4, confidence=0.5)


def test_bootstrap_ignores_non_finite_values_and_needs_two():
    assert bootstrap_mean_ci(np.r_[X, np.nan, np.inf, -np.inf]) == _scipy_ci(X)
    assert all(np.isnan(bootstrap_mean_ci([1.0, np.nan])))
    assert all(np.isnan(bootstrap_mean_ci([])))
    lo, hi = bootstrap_mean_ci([1.0, 2.0])  # two values are enough
    assert np.isfinite(lo) and np.isfinite(hi) and lo < hi
    assert bootstrap_mean_ci([2.5, 2.5, 2.5]) == (2.5, 2.5)


def test_bootstrap_falls_back_to_the_percentile_interval_when_bca_is_undefined(monkeypatch):
    real = stats.bootstrap
    methods = []

    def bca_undefined(*args, method, **kw):
        methods.append(method)
        res = real(*args, method=method, **kw)
        if method == "BCa":
            res.confidence_interval = type(res.confidence_interval)(
                np.nan, res.confidence_interval.high
            )
        return res

    rng = np.random.default_rng(0)  # the percentile pass continues the BCa pass's stream
    real((X,), np.mean, n_resamples=2000, method="BCa", vectorized=True, rng=rng)
    ref = real(
        (X,), np.mean, n_resamples=2000, method="percentile", vectorized=True, rng=rng
    ).confidence_interval
    monkeypatch.setattr(stats, "bootstrap", bca_undefined)
    assert bootstrap_mean_ci(X) == (ref.low, ref.high)
    assert methods == ["BCa", "percentile"]


def _exact_p(d):
    """Share of the 2^n sign patterns with |Σ ± d| >= |Σ d|, in exact arithmetic: decimal
    fractions for short lists, integers for eighths (any length)."""
    eighths = np.asarray(d) * 8
    if np.all(eighths == np.round(eighths)):
        q8 = eighths.astype(np.int64)
        signs = np.array(list(itertools.product((1, -1), repeat=len(q8))), dtype=np.int64)
        return float(np.mean(np.abs(signs @ q8) >= abs(q8.sum())))
    q = [Fraction(str(v)) for v in d]
    obs = abs(sum(q))
    hits = sum(
        abs(sum(s * v for s, v in zip(signs, q, strict=False))) >= obs
        for signs in itertools.product((1, -1), repeat=len(q))
    )
    return hits / 2 ** len(q)


@pytest.mark.parametrize(
    "d",
    [
        [1.0, 2.0, 3.0],
        [0.1, 0.2, -0.3, 0.7],
        [0.5, -0.5, 1.25, 0.75, 2.0],
        [3.1, -0.4, 2.2, 1.7, -1.1, 0.9],
        [0.0, 0.0],
        [4.0],
        [645972.2, 756546.9, -1402519.1, 589262.5],
    ],
)
def test_sign_flip_exact_p_counts_patterns_at_least_as_extreme_ties_included(d):
    # [0.1, 0.2, -0.3, 0.7]: flipping the first three gives 0.7 exactly, in floats 0.7 - 5.6e-17;
    # the last case: a tie that floats miss by 2.3e-10 (the tolerance must scale with |d|)
    assert sign_flip_pvalue(d) == pytest.approx(_exact_p(d), abs=1e-12)


def test_sign_flip_p_of_nothing_is_nan_and_non_finite_values_are_dropped():
    assert np.isnan(sign_flip_pvalue([]))
    assert np.isnan(sign_flip_pvalue([np.nan]))
    assert sign_flip_pvalue([1.0, 2.0, 3.0, np.nan, np.inf]) == 0.25


def test_sign_flip_is_exact_up_to_exact_max_n_then_monte_carlo():
    d16 = np.arange(1, 17) / 8.0  # exact in binary: float sums are exact, ties are real ties
    d16[::3] *= -1
    p16 = sign_flip_pvalue(d16)
    assert p16 == pytest.approx(_exact_p(d16.tolist()), abs=1e-12)
    assert (p16 * 2**16) == pytest.approx(round(p16 * 2**16), abs=1e-6)
    assert st.EXACT_MAX_N == 16 and st.N_PERMUTATIONS == 10_000
    # one more value: Monte Carlo, p = (1 + hits) / (1 + n_perm), never 0
    d17 = np.r_[d16, 0.875]
    p17 = sign_flip_pvalue(d17)
    assert p17 * 10_001 == pytest.approx(round(p17 * 10_001), abs=1e-6)
    assert p17 == pytest.approx(_exact_p(d17.tolist()), abs=0.015)
    assert sign_flip_pvalue(d17) == sign_flip_pvalue(d17, rng=np.random.default_rng(0))
    assert sign_flip_pvalue(d17) != sign_flip_pvalue(
        d17, rng=np.random.default_rng(1)
    )  # rng is used
    assert sign_flip_pvalue(d17, n_perm=10_000, exact_max_n=17) == pytest.approx(
        _exact_p(d17.tolist()), abs=1e-12
    )
    # exact_max_n is honoured below 16 too
    p_mc = sign_flip_pvalue(
        [1.0, 2.0, 3.0], exact_max_n=2, n_perm=4500, rng=np.random.default_rng(5)
    )
    assert p_mc * 4501 == pytest.approx(round(p_mc * 4501), abs=1e-6) and p_mc == pytest.approx(
        0.25, abs=0.03
    )


def test_sign_flip_monte_carlo_p_is_one_over_n_plus_one_when_nothing_is_as_extreme():
    d = np.full(40, 1.0)  # only the identity and the full flip reach |sum| = 40: P = 2 / 2^40
    assert sign_flip_pvalue(d) == 1 / 10_001
    assert sign_flip_pvalue(d, n_perm=3000) == 1 / 3001
    balanced = np.r_[np.full(20, 1.0), np.full(20, -1.0)]  # sum 0: every pattern is as extreme
    assert sign_flip_pvalue(balanced, n_perm=2500) == 1.0


def _long(ys: dict, blocks: dict | None = None) -> pd.DataFrame:
    rows = []
    for c, v in ys.items():
        for i, y in enumerate(v):
            rows.append(
                {"condition": c, "return": y, **({"block": blocks[c][i]} if blocks else {})}
            )
    return pd.DataFrame(rows)


def _interaction_f_by_lstsq(long: pd.DataFrame, block: bool):
    """F test of the po x dyn column: full vs reduced OLS fits with numpy (type II = this for the
    highest-order term)."""
    po = long["condition"].isin(["C2", "C4"]).to_numpy(float)
    dyn = long["condition"].isin(["C3", "C4"]).to_numpy(float)
    y = long["return"].to_numpy(float)
    cols = [np.ones_like(y), po, dyn]
    if block:
        levels = sorted(long["block"].unique())
        cols += [(long["block"] == b).to_numpy(float) for b in levels[1:]]
    reduced = np.column_stack(cols)
    full = np.column_stack(cols + [po * dyn])

    def ssr(a):
        coef, *_ = np.linalg.lstsq(a, y, rcond=None)
        return float(((y - a @ coef) ** 2).sum())

    df_resid = len(y) - full.shape[1]
    f = (ssr(reduced) - ssr(full)) / (ssr(full) / df_resid)
    return stats.f.sf(f, 1, df_resid)


def test_anova_p_with_and_without_the_block_term_matches_least_squares_by_hand():
    rng = np.random.default_rng(8)
    n = 5
    effect = rng.normal(0, 3.0, n)  # per-seed offsets: the block term soaks them up
    means = {"C1": 10.0, "C2": 9.0, "C3": 8.0, "C4": 6.0}
    ys = {c: m + effect + rng.normal(0, 1.0, n) for c, m in means.items()}
    long = _long(ys, {c: [f"s{i}" for i in range(n)] for c in ys})
    p_plain, p_block = anova_interaction_p(long), anova_interaction_p(long, block="block")
    assert p_plain == pytest.approx(_interaction_f_by_lstsq(long, block=False), rel=1e-6)
    assert p_block == pytest.approx(_interaction_f_by_lstsq(long, block=True), rel=1e-6)
    assert p_block < p_plain  # blocking removed the seed variance


def test_anova_two_blocks_one_residual_degree_of_freedom_and_a_large_offset():
    rng = np.random.default_rng(4)
    ys = {
        c: m + np.array([0.0, 2.0]) + rng.normal(0, 0.5, 2)
        for c, m in {"C1": 10.0, "C2": 9.0, "C3": 8.0, "C4": 6.0}.items()
    }
    long = _long(ys, {c: ["s0", "s1"] for c in ys})
    assert anova_interaction_p(long, block="block") == pytest.approx(
        _interaction_f_by_lstsq(long, True), rel=1e-6
    )
    five = _long({"C1": [3.0, 3.4], "C2": [2.0], "C3": [2.1], "C4": [0.5]})  # df_resid = 1
    assert anova_interaction_p(five) == pytest.approx(
        _interaction_f_by_lstsq(five, False), rel=1e-6
    )
    # returns near 1e8 with a small interaction: a real fit, not an "exact" one
    small = {
        c: 1e8 + m + rng.normal(0, 1e-3, 3)
        for c, m in {"C1": 0.0, "C2": 0.0, "C3": 0.0, "C4": 2e-3}.items()
    }
    off = _long(small)
    ref = _long({c: v - 1e8 for c, v in small.items()})
    p = anova_interaction_p(off)
    assert 1e-6 < p < 1 and p == pytest.approx(_interaction_f_by_lstsq(ref, False), rel=1e-3)


def test_anova_ignores_a_single_block_and_drops_non_numeric_returns():
    rng = np.random.default_rng(2)
    ys = {c: rng.normal(m, 1.0, 4) for c, m in {"C1": 5.0, "C2": 4.0, "C3": 3.0, "C4": 0.0}.items()}
    long = _long(ys, {c: ["only"] * 4 for c in ys})
    assert anova_interaction_p(long, block="block") == pytest.approx(
        anova_interaction_p(long), rel=1e-12
    )
    dirty = pd.concat([long, pd.DataFrame([{"condition": "C4", "return": "n/a", "block": "only"}])])
    assert anova_interaction_p(dirty) == pytest.approx(anova_interaction_p(long), rel=1e-12)


def test_anova_degenerate_designs():
    ys = {"C1": [1.0, 2.0], "C2": [1.0, 2.0], "C3": [0.0, 1.0]}
    assert np.isnan(anova_interaction_p(_long(ys)))  # a missing cell
    one_each = {"C1": [3.0], "C2": [2.0], "C3": [2.0], "C4": [0.0]}
    assert np.isnan(anova_interaction_p(_long(one_each)))  # no residual degrees of freedom
    exact = {"C1": [3.0, 3.0], "C2": [2.0, 2.0], "C3": [2.0, 2.0], "C4": [0.0, 0.0]}
    assert (
        anova_interaction_p(_long(exact)) == 0.0
    )  # zero residuals, interaction 3 - 2 - 2 + 0 = -1
    additive = {"C1": [3.0, 3.0], "C2": [2.0, 2.0], "C3": [2.0, 2.0], "C4": [1.0, 1.0]}
    assert np.isnan(anova_interaction_p(_long(additive)))  # zero residuals and no interaction
    big = {
        c: [1e6 * v for v in vals] for c, vals in exact.items()
    }  # tolerances scale with the data
    assert anova_interaction_p(_long(big)) == 0.0
    big_additive = {c: [1e6 * v for v in vals] for c, vals in additive.items()}
    assert np.isnan(anova_interaction_p(_long(big_additive)))
