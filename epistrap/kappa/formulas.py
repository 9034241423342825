"""The formulas of paper Sec. 2.2, pure and vectorised: σ_θ (Eq. sigma_theta), σ_s (Eq.
sigma_s), κ = σ_θ + σ_s (Eq. kappa_approx), and the per-dim surprise σ_θ standardises
(Eq. MSE_ensemble and its variants). :class:`~epistrap.kappa.estimator.KappaEstimator` applies
them to its ensemble's errors."""

from __future__ import annotations

import numpy as np

from epistrap.utils import EpistrapError

MSE_DIMS = ("observed", "all")
#: σ_θ variants (``kappa.sigma_theta``): what per-dim quantity is standardised against the buffer
SIGMA_THETA_VARIANTS = ("paper", "nll", "epistemic")
NOISE_FLOORS = ("oob", "in_bag", "holdout")
STANDARDISE = ("moments", "robust")
MAD_TO_SD = 1.4826  # 1 / Φ⁻¹(3/4): the MAD of a Gaussian times this is its standard deviation
_EPS = 1e-12


def sigma_theta(mse, mu0, sigma0, clip_c: float = 5.0):
    """Eq. (sigma_theta): ``clip((MSE_t − μ0)/σ0, 0, C) / C`` ∈ [0, 1]. A non-positive σ0 (a
    constant baseline error) gives 0 rather than a division by zero."""
    mse, mu0, sigma0 = np.asarray(mse, float), np.asarray(mu0, float), np.asarray(sigma0, float)
    ok = sigma0 > _EPS
    z = (mse - mu0) / np.where(ok, sigma0, 1.0) * ok
    return _scalar_or_array(np.minimum(np.maximum(z, 0.0), clip_c) / clip_c)


def sigma_s(po, delay_steps, c_tau: float = 0.3, active=True):
    """Eq. (sigma_s): ``PO + Delay·(1 + PO)`` with ``Delay = clip(c_τ·τ, 0, 1)``; 0 where the
    stressor is not active (before onset). PO = d_masked/d_total ∈ [0, 1], so σ_s ∈ [0, 3]."""
    po, tau = np.asarray(po, float), np.asarray(delay_steps, float)
    delay = np.clip(c_tau * tau, 0.0, 1.0)
    return _scalar_or_array(np.where(np.asarray(active, bool), po + delay * (1.0 + po), 0.0))


def kappa(sigma_theta_value, sigma_s_value):
    """Eq. (kappa_approx): ``κ = σ_θ + σ_s`` ∈ [0, 4] (entropy-additive bound, App. A)."""
    return _scalar_or_array(np.asarray(sigma_theta_value, float) + np.asarray(sigma_s_value, float))


def _scalar_or_array(x: np.ndarray):
    return float(x) if np.ndim(x) == 0 else x


def per_dim_score(mean, var, yn, variant: str = "paper", weights=None):
    """Per-transition per-dim surprise ``[B, d]`` from member means and variances ``[M, B, d]``
    (normalised units) and the observed ``yn [B, d]``; ``weights [M, B, 1]`` average the members
    (default uniform). σ_θ standardises its sum over the selected dims against the buffer.

    - ``paper``: squared error, member mean (Eq. MSE_ensemble).
    - ``nll``: negative log-likelihood of yn under the ensemble's moment-matched Gaussian
      N(μ̄, σ̄²_ale + σ²_epi) — noise within the predicted variance is not surprise.
    - ``epistemic``: ``log(1 + σ²_epi / σ̄²_ale)``, MaxInfoRL's information gain per dim: member
      disagreement relative to the predicted noise; yn does not enter.
    """
    mean, var, yn = np.asarray(mean, float), np.asarray(var, float), np.asarray(yn, float)
    w = (
        np.full(mean.shape[:2] + (1,), 1.0 / mean.shape[0])
        if weights is None
        else np.asarray(weights, float)
    )
    if variant == "paper":
        return (((mean - yn) ** 2) * w).sum(0)
    mu = (mean * w).sum(0)
    ale = np.maximum((var * w).sum(0), 1e-8)
    epi = (((mean - mu) ** 2) * w).sum(0)
    if variant == "nll":
        total = ale + epi
        return 0.5 * (np.log(2 * np.pi * total) + (yn - mu) ** 2 / total)
    if variant == "epistemic":
        return np.log1p(epi / ale)
    raise EpistrapError(
        f"kappa.sigma_theta must be one of {'|'.join(SIGMA_THETA_VARIANTS)}, got {variant!r}"
    )
