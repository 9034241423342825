"""Regime selector and κ schedules (paper Table 1): boundaries, monotonicity, thresholds."""

from __future__ import annotations

import numpy as np
import pytest

from epistrap.config import EnvConfig, RegimeConfig
from epistrap.regime import (
    REGIME_NAMES,
    alpha,
    delta,
    regime_names,
    resolve_thresholds,
    select_regime,
    validate_regime_config,
)
from epistrap.utils import EpistrapError

KAPPA = np.linspace(0.0, 1.5, 301)


def test_regime_boundaries_are_inclusive_for_transition():
    k = np.array([0.0, 0.1999, 0.2, 0.35, 0.5, 0.5001, 4.0])
    # integer codes
    np.testing.assert_array_equal(select_regime(k, 0.2, 0.5), [0, 0, 1, 1, 1, 2, 2])
    assert REGIME_NAMES == ("low", "transition", "high")
    assert select_regime(0.036, 0.2, 0.5) == 0 and isinstance(select_regime(0.6, 0.2, 0.5), int)
    assert list(regime_names(select_regime([0.036, 0.332, 1.376], 0.2, 0.5))) == [
        "low",
        "transition",
        "high",
    ]


def test_alpha_increasing_with_endpoints():
    a = alpha(KAPPA, 0.2, 0.5, alpha_max=2.0)
    assert np.all(np.diff(a) >= 0)
    assert np.all(a[KAPPA < 0.2] == 0) and np.all(a[KAPPA > 0.5] == 2.0)
    assert alpha(0.35, 0.2, 0.5, 2.0) == pytest.approx(1.0)  # linear in Transition


def test_delta_decreasing_with_endpoints():
    d = delta(KAPPA, 0.2, 0.5, delta_max=1.0, delta_min=0.1)
    assert np.all(np.diff(d) <= 0)
    assert np.all(d[KAPPA < 0.2] == 1.0) and np.allclose(d[KAPPA > 0.5], 0.1)
    assert delta(0.35, 0.2, 0.5, 1.0, 0.1) == pytest.approx(0.55)
    with pytest.raises(EpistrapError, match="delta_min"):
        delta(0.3, 0.2, 0.5, delta_max=0.1, delta_min=0.5)


def test_equal_thresholds_give_a_step():
    # exact: a step gives 0 or alpha_max itself, no arithmetic in between
    np.testing.assert_array_equal(alpha([0.29, 0.3, 0.31], 0.3, 0.3, 1.0), [0.0, 1.0, 1.0])
    np.testing.assert_array_equal(select_regime([0.29, 0.3, 0.31], 0.3, 0.3), [0, 1, 2])


def test_resolve_thresholds_regime_overrides_env():
    env = EnvConfig(tau_low=0.2, tau_high=0.5)
    assert resolve_thresholds(RegimeConfig(), env) == (0.2, 0.5)
    assert resolve_thresholds(RegimeConfig(tau_low=0.1), env) == (0.1, 0.5)
    assert resolve_thresholds(RegimeConfig(tau_low=0.3, tau_high=0.9), env) == (0.3, 0.9)
    assert resolve_thresholds(
        {"tau_low": None, "tau_high": 0.7}, {"tau_low": 0.2, "tau_high": 0.5}
    ) == (0.2, 0.7)


@pytest.mark.parametrize(
    "lo,hi,match", [(0.6, 0.5, "tau_low=0.6 > tau_high=0.5"), (-0.1, 0.5, "tau_low=-0.1")]
)
def test_bad_thresholds_raise(lo, hi, match):
    with pytest.raises(EpistrapError, match=match):
        resolve_thresholds(RegimeConfig(tau_low=lo, tau_high=hi), EnvConfig())
    with pytest.raises(EpistrapError):
        select_regime(0.3, lo, hi)


def test_validate_regime_config():
    validate_regime_config(RegimeConfig(name="passive"))
    validate_regime_config(RegimeConfig(name="adaptive"))  # acts at run time (regime.adaptive)
    with pytest.raises(EpistrapError, match="'greedy'"):
        validate_regime_config(RegimeConfig(name="greedy"))
    with pytest.raises(EpistrapError, match="alpha_max"):
        validate_regime_config(RegimeConfig(alpha_max=-1.0))
