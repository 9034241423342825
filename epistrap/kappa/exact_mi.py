"""Exact entropies and mutual information of a discrete joint belief b(s, θ) (paper Eq.
kappa_compound ``κ = I(s; θ | b_t)``, chain rule Eq. app_chain
``I = H(s) + H(θ) − H(s, θ)``), in nats.

The joint is an array whose last two axes are (s, θ); leading axes are a batch. Zero cells are
fine (0·log 0 = 0). The joint is normalised over its last two axes before use.
"""

from __future__ import annotations

import numpy as np

from epistrap.utils import EpistrapError


def _normalised(joint) -> np.ndarray:
    p = np.asarray(joint, dtype=np.float64)
    if p.ndim < 2:
        raise EpistrapError(f"joint belief needs axes (s, theta), got shape {p.shape}")
    if np.any(p < 0) or not np.all(np.isfinite(p)):
        raise EpistrapError("joint belief has negative or non-finite entries")
    total = p.sum(axis=(-2, -1), keepdims=True)
    if np.any(total <= 0):
        raise EpistrapError("joint belief has zero total mass")
    return p / total


def entropy(p, axis=None) -> np.ndarray:
    """Shannon entropy ``−Σ p log p`` (nats) of an already normalised pmf, over ``axis``."""
    p = np.asarray(p, dtype=np.float64)
    logp = np.log(np.where(p > 0, p, 1.0))  # 0·log 0 := 0
    return -(p * logp).sum(axis=axis)


def entropies(joint) -> dict:
    """``H(s)``, ``H(θ)``, ``H(s,θ)``, ``H(s|θ)`` (the App. A slack) and ``I(s;θ)`` of a joint
    belief."""
    p = _normalised(joint)
    h_s = entropy(p.sum(-1), axis=-1)
    h_theta = entropy(p.sum(-2), axis=-1)
    h_joint = entropy(p, axis=(-2, -1))
    mi = np.maximum(h_s + h_theta - h_joint, 0.0)  # ≥ 0 analytically; clip rounding noise
    return {
        "H_s": h_s,
        "H_theta": h_theta,
        "H_joint": h_joint,
        "H_s_given_theta": h_joint - h_theta,
        "I": mi,
    }


def mutual_information(joint):
    """Exact ``I(s; θ | b) = H(s) + H(θ) − H(s, θ)`` in nats (float, or array for a batch)."""
    mi = entropies(joint)["I"]
    return float(mi) if np.ndim(mi) == 0 else mi
