"""Regime selector and κ-driven schedules (paper Sec. 2.2 regimes, Table 1, MaxInfoRL objective).

Pure, vectorised functions of κ (scalars in -> Python scalars out, arrays in -> arrays out):
- ``select_regime``: Low ``κ < τ_low`` (0), Transition ``τ_low ≤ κ ≤ τ_high`` (1), High ``κ > τ_high`` (2).
- ``alpha``: MaxInfoRL weight α(κ), monotone increasing: 0 below τ_low, α_max above τ_high,
  linear in between ("≈0 in Low, dominant in High").
- ``delta``: safety budget δ(κ) of ``E[R_risk] ≤ δ(κ)``, monotone decreasing: δ_max in Low,
  δ_min in High, linear in between ("tightening as κ rises").
With τ_low == τ_high the ramp degenerates to a step at τ (κ ≥ τ counts as past it).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Tuple

import numpy as np

from epistrap.contracts import REGIME_NAMES
from epistrap.utils import EpistrapError

LOW, TRANSITION, HIGH = 0, 1, 2
REGIME_MODES = ("passive",)  # "adaptive" (acting on the regime) is not implemented yet


def _out(x: np.ndarray, like):
    return x.item() if np.ndim(like) == 0 else x


def check_thresholds(tau_low: float, tau_high: float) -> None:
    if tau_low is None or tau_high is None:
        raise EpistrapError(f"regime thresholds must be set, got tau_low={tau_low}, tau_high={tau_high}")
    if tau_low < 0 or tau_high < 0:
        raise EpistrapError(f"regime thresholds must be >= 0, got tau_low={tau_low}, tau_high={tau_high}")
    if tau_low > tau_high:
        raise EpistrapError(f"regime thresholds need tau_low <= tau_high, got tau_low={tau_low} > tau_high={tau_high}")


def select_regime(kappa, tau_low: float, tau_high: float):
    """Regime code 0 low / 1 transition / 2 high (``REGIME_NAMES[code]`` names it)."""
    check_thresholds(tau_low, tau_high)
    k = np.asarray(kappa, dtype=np.float64)
    code = np.where(k < tau_low, LOW, np.where(k > tau_high, HIGH, TRANSITION)).astype(np.int64)
    return _out(code, kappa)


def regime_names(codes):
    """Codes -> names (``"low"``...); a scalar code gives a str."""
    names = np.asarray(REGIME_NAMES, dtype=object)[np.asarray(codes, dtype=np.int64)]
    return _out(names, codes)


def _ramp(kappa, tau_low: float, tau_high: float) -> np.ndarray:
    """0 below τ_low, 1 above τ_high, linear in between (a step when τ_low == τ_high)."""
    check_thresholds(tau_low, tau_high)
    k = np.asarray(kappa, dtype=np.float64)
    if tau_high == tau_low:
        return (k >= tau_low).astype(np.float64)
    return np.clip((k - tau_low) / (tau_high - tau_low), 0.0, 1.0)


def alpha(kappa, tau_low: float, tau_high: float, alpha_max: float = 1.0):
    """MaxInfoRL information weight α(κ) ∈ [0, α_max], monotone increasing in κ."""
    if alpha_max < 0:
        raise EpistrapError(f"regime.alpha_max must be >= 0, got {alpha_max}")
    return _out(alpha_max * _ramp(kappa, tau_low, tau_high), kappa)


def delta(kappa, tau_low: float, tau_high: float, delta_max: float = 1.0, delta_min: float = 0.1):
    """κ-adaptive safety budget δ(κ) ∈ [δ_min, δ_max], monotone decreasing in κ."""
    if not 0 <= delta_min <= delta_max:
        raise EpistrapError(f"regime needs 0 <= delta_min <= delta_max, got delta_min={delta_min}, delta_max={delta_max}")
    return _out(delta_max - (delta_max - delta_min) * _ramp(kappa, tau_low, tau_high), kappa)


def _get(cfg: Any, key: str):
    if cfg is None:
        return None
    return cfg.get(key) if isinstance(cfg, Mapping) else getattr(cfg, key, None)


def resolve_thresholds(regime_cfg: Any, env_cfg: Any) -> Tuple[float, float]:
    """(τ_low, τ_high): each from ``regime`` when set (not None), else the env's calibrated value."""
    lo, hi = _get(regime_cfg, "tau_low"), _get(regime_cfg, "tau_high")
    tau_low = float(lo) if lo is not None else _get(env_cfg, "tau_low")
    tau_high = float(hi) if hi is not None else _get(env_cfg, "tau_high")
    check_thresholds(tau_low, tau_high)
    return float(tau_low), float(tau_high)


def validate_regime_config(cfg: Any) -> None:
    """Value checks for a RegimeConfig (thresholds are checked by ``resolve_thresholds``)."""
    name = _get(cfg, "name")
    if name == "adaptive":
        raise EpistrapError("regime.name='adaptive' is not implemented yet: regimes are computed and logged "
                            "(passive); no agent acts on them")
    if name not in REGIME_MODES:
        raise EpistrapError(f"regime.name must be one of {'|'.join(REGIME_MODES)}, got {name!r}")
    a_max = _get(cfg, "alpha_max")
    if a_max is not None and a_max < 0:
        raise EpistrapError(f"regime.alpha_max must be >= 0, got {a_max}")
    d_max, d_min = _get(cfg, "delta_max"), _get(cfg, "delta_min")
    if d_max is not None and d_min is not None and not 0 <= d_min <= d_max:
        raise EpistrapError(f"regime needs 0 <= delta_min <= delta_max, got delta_min={d_min}, delta_max={d_max}")
