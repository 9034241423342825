"""Regimes as pure functions of κ (paper Table 1): selector, α(κ), δ(κ), threshold resolution."""

from epistrap.regime.selector import (
    HIGH,
    LOW,
    REGIME_NAMES,
    TRANSITION,
    alpha,
    check_thresholds,
    delta,
    regime_names,
    resolve_thresholds,
    schedules,
    select_regime,
    validate_regime_config,
)

__all__ = [
    "HIGH",
    "LOW",
    "REGIME_NAMES",
    "TRANSITION",
    "alpha",
    "check_thresholds",
    "delta",
    "regime_names",
    "resolve_thresholds",
    "schedules",
    "select_regime",
    "validate_regime_config",
]
