"""Regime selector and κ-driven schedules (paper Sec. 2.2 regimes, Table 1, MaxInfoRL objective).

Pure, vectorised functions of κ (scalars in -> Python scalars out, arrays in -> arrays out):
- ``select_regime``: Low ``κ < τ_low`` (0), Transition ``τ_low ≤ κ ≤ τ_high`` (1), High
  ``κ > τ_high`` (2).
- ``alpha``: MaxInfoRL weight α(κ), monotone increasing: 0 below τ_low, α_max above τ_high,
  linear in between ("≈0 in Low, dominant in High"); ``schedule="sigmoid"``:
  α_max·σ(8(κ − τ_mid)/(τ_high − τ_low)), 1.8 % of α_max at τ_low, 98.2 % at τ_high.
- ``delta``: safety budget δ(κ) of ``E[R_risk] ≤ δ(κ)``, monotone decreasing: δ_max in Low,
  δ_min in High, linear in between ("tightening as κ rises").
With τ_low == τ_high the ramp degenerates to a step at τ (κ ≥ τ counts as past it).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from epistrap.contracts import REGIME_NAMES
from epistrap.utils import EpistrapError

LOW, TRANSITION, HIGH = 0, 1, 2
REGIME_MODES = ("passive", "adaptive")
ALPHA_SCHEDULES = ("linear", "sigmoid", "auto")  # auto: κ-free, tuned by the trainer


def _out(x: np.ndarray, like):
    return x.item() if np.ndim(like) == 0 else x


def check_thresholds(tau_low: float, tau_high: float) -> None:
    if tau_low is None or tau_high is None:
        raise EpistrapError(
            f"regime thresholds must be set, got tau_low={tau_low}, tau_high={tau_high}"
        )
    if tau_low < 0 or tau_high < 0:
        raise EpistrapError(
            f"regime thresholds must be >= 0, got tau_low={tau_low}, tau_high={tau_high}"
        )
    if tau_low > tau_high:
        raise EpistrapError(
            "regime thresholds need tau_low <= tau_high, "
            f"got tau_low={tau_low} > tau_high={tau_high}"
        )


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


def _sigmoid_ramp(kappa, tau_low: float, tau_high: float) -> np.ndarray:
    check_thresholds(tau_low, tau_high)
    k = np.asarray(kappa, dtype=np.float64)
    if tau_high == tau_low:
        return (k >= tau_low).astype(np.float64)
    z = 8.0 * (k - 0.5 * (tau_low + tau_high)) / (tau_high - tau_low)
    return 1.0 / (1.0 + np.exp(-np.clip(z, -60, 60)))


def alpha(kappa, tau_low: float, tau_high: float, alpha_max: float = 1.0, schedule: str = "linear"):
    """MaxInfoRL information weight α(κ) ∈ [0, α_max], monotone increasing in κ."""
    if alpha_max < 0:
        raise EpistrapError(f"regime.alpha_max must be >= 0, got {alpha_max}")
    if schedule == "linear":
        return _out(alpha_max * _ramp(kappa, tau_low, tau_high), kappa)
    if schedule == "sigmoid":
        return _out(alpha_max * _sigmoid_ramp(kappa, tau_low, tau_high), kappa)
    raise EpistrapError(
        f"regime.alpha_schedule={schedule!r}: expected linear or sigmoid here "
        f"(auto is tuned by the trainer, not a function of kappa)"
    )


def delta(kappa, tau_low: float, tau_high: float, delta_max: float = 1.0, delta_min: float = 0.1):
    """κ-adaptive safety budget δ(κ) ∈ [δ_min, δ_max], monotone decreasing in κ."""
    if not 0 <= delta_min <= delta_max:
        raise EpistrapError(
            "regime needs 0 <= delta_min <= delta_max, "
            f"got delta_min={delta_min}, delta_max={delta_max}"
        )
    return _out(delta_max - (delta_max - delta_min) * _ramp(kappa, tau_low, tau_high), kappa)


def schedules(
    kappa, tau_low: float, tau_high: float, regime_cfg: Any, alpha_auto: float = float("nan")
):
    """(α, δ) arrays of κ under a RegimeConfig: ``alpha_schedule`` linear / sigmoid, or ``auto``
    (κ-free: ``alpha_auto`` everywhere, the trainer's tuned value); δ from δ_max / δ_min."""
    k = np.asarray(kappa, dtype=np.float64)
    sched = _get(regime_cfg, "alpha_schedule") or "linear"
    a = (
        np.full(k.shape, float(alpha_auto))
        if sched == "auto"
        else np.asarray(alpha(k, tau_low, tau_high, float(_get(regime_cfg, "alpha_max")), sched))
    )
    d = np.asarray(
        delta(
            k,
            tau_low,
            tau_high,
            float(_get(regime_cfg, "delta_max")),
            float(_get(regime_cfg, "delta_min")),
        )
    )
    return a, d


def _get(cfg: Any, key: str):
    if cfg is None:
        return None
    return cfg.get(key) if isinstance(cfg, Mapping) else getattr(cfg, key, None)


def resolve_thresholds(regime_cfg: Any, env_cfg: Any) -> tuple[float, float]:
    """(τ_low, τ_high): each from ``regime`` when set (not None), else the env's calibrated
    value."""
    lo, hi = _get(regime_cfg, "tau_low"), _get(regime_cfg, "tau_high")
    tau_low = float(lo) if lo is not None else _get(env_cfg, "tau_low")
    tau_high = float(hi) if hi is not None else _get(env_cfg, "tau_high")
    check_thresholds(tau_low, tau_high)
    return float(tau_low), float(tau_high)


def validate_regime_config(cfg: Any) -> None:
    """Value checks for a RegimeConfig (thresholds are checked by ``resolve_thresholds``)."""
    name = _get(cfg, "name")
    if name not in REGIME_MODES:
        raise EpistrapError(f"regime.name must be one of {'|'.join(REGIME_MODES)}, got {name!r}")
    a_max = _get(cfg, "alpha_max")
    if a_max is not None and a_max < 0:
        raise EpistrapError(f"regime.alpha_max must be >= 0, got {a_max}")
    d_max, d_min = _get(cfg, "delta_max"), _get(cfg, "delta_min")
    if d_max is not None and d_min is not None and not 0 <= d_min <= d_max:
        raise EpistrapError(
            f"regime needs 0 <= delta_min <= delta_max, got delta_min={d_min}, delta_max={d_max}"
        )
    sched = _get(cfg, "alpha_schedule")
    if sched is not None and sched not in ALPHA_SCHEDULES:
        raise EpistrapError(
            f"regime.alpha_schedule={sched!r}: expected one of {'|'.join(ALPHA_SCHEDULES)}"
        )
    k = _get(cfg, "dis_candidates")
    if k is not None and int(k) < 1:
        raise EpistrapError(f"regime.dis_candidates={k}: need K >= 1 candidate actions")
    noise = _get(cfg, "dis_noise")
    if noise is not None and noise < 0:
        raise EpistrapError(f"regime.dis_noise={noise}: must be >= 0")
    limp = _get(cfg, "limp_scale")
    if limp is not None and not 0 < limp <= 1:
        raise EpistrapError(f"regime.limp_scale={limp}: expected a value in (0, 1]")
    for key in ("alpha_target", "alpha_lr"):
        v = _get(cfg, key)
        if v is not None and v < 0:
            raise EpistrapError(f"regime.{key}={v}: must be >= 0")
