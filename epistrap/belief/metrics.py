"""Pure functions of a :class:`~epistrap.belief.posterior.Posterior` (paper Sec. 5.1, 5.4:
information-aware metrics), the API the evaluator, κ and the analysis call.

θ arrays are ``[N, K]`` in the order of ``post.components`` (e.g. ``action_delay, mass,
friction, gear``): the delay in steps (nominal 0), each scale as a ratio to nominal (nominal 1);
``epistrap.belief.targets.theta_vector`` turns an ``info["privileged"]["theta"]`` dict into one
row. The posterior of component j is a mixture: an atom at its nominal value with weight
1 − P(kind_j) and the kind's head (a delay categorical, or a log-scale Gaussian mixture) with
weight P(kind_j).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.special import ndtr

from epistrap.belief.posterior import Posterior
from epistrap.utils import EpistrapError


def _nominal(kind: str) -> float:
    return 0.0 if kind == "action_delay" else 1.0


def _true_kind(post: Posterior, theta: np.ndarray) -> np.ndarray:
    """Index into ``post.dyn_kinds`` of each θ row's kind (0 = nominal; first off-nominal)."""
    off = np.zeros(theta.shape, dtype=bool)
    for j, k in enumerate(post.components):
        x = theta[:, j]
        off[:, j] = x > 0.5 if k == "action_delay" else np.abs(np.log(np.maximum(x, 1e-12))) > 1e-6
    return np.where(off.any(1), np.argmax(off, 1) + 1, 0)


def _theta(post: Posterior, theta_true) -> np.ndarray:
    t = np.asarray(theta_true, dtype=np.float64).reshape(post.n, -1)
    if t.shape[1] != len(post.components):
        raise EpistrapError(
            f"theta_true has {t.shape[1]} components, the belief {len(post.components)} "
            f"({', '.join(post.components)})"
        )
    return t


def theta_mean(post: Posterior) -> np.ndarray:
    """E_q[θ] ``[N, K]``: P(kind)·E[param | kind] + (1 − P(kind))·nominal per component."""
    out = np.zeros((post.n, len(post.components)))
    for j, k in enumerate(post.components):
        p = post.p_of(k)
        if k == "action_delay":
            steps = np.arange(1, post.delay_probs.shape[1] + 1)
            out[:, j] = p * (post.delay_probs * steps).sum(1)
        else:
            out[:, j] = p * post.scale_mean[k] + (1 - p)
    return out


def theta_ranges(theta_rows) -> np.ndarray:
    """max − min of each component over the rows of a configuration's data (the probe's range)."""
    t = np.asarray(theta_rows, dtype=np.float64)
    return t.max(0) - t.min(0) if len(t) else np.zeros(t.shape[1:])


def epistemic_gap(post: Posterior, theta_true, ranges=None) -> np.ndarray:
    """Per row ``mean_j ((E_q[θ_j] − θ_j) / range_j)²`` over the components with range > 0 —
    the units of ``epistrap/analysis/probe.py``: ``range_j`` = max − min of θ_j in the data
    (``ranges`` None: over these rows, :func:`theta_ranges`; pass the configuration's ranges
    when calling per step). 0 = the belief's mean is the truth, 1 = off by the whole shift
    (e.g. "nothing changed" on a shifted row), 0.25 = the midpoint. NaN when no component varies."""
    t = _theta(post, theta_true)
    rng = theta_ranges(t) if ranges is None else np.asarray(ranges, dtype=np.float64)
    keep = rng > 1e-12
    if not keep.any():
        return np.full(post.n, np.nan)
    err = (theta_mean(post)[:, keep] - t[:, keep]) / rng[keep]
    return (err**2).mean(1)


def _mixture_cdf(post: Posterior, j: int, x: np.ndarray, strict: bool) -> np.ndarray:
    """P(θ_j < x) (``strict``) or P(θ_j ≤ x) under q, per row."""
    k = post.components[j]
    p, nom = post.p_of(k), _nominal(k)
    atom = (1 - p) * ((x > nom) if strict else (x >= nom))
    if k == "action_delay":
        steps = np.arange(1, post.delay_probs.shape[1] + 1)
        below = (steps[None] < x[:, None]) if strict else (steps[None] <= x[:, None])
        return atom + p * (post.delay_probs * below).sum(1)
    z = (np.log(np.maximum(x, 1e-12))[:, None] - post.scale_mu[k]) / post.scale_sigma[k]
    return atom + p * (post.scale_w[k] * ndtr(z)).sum(1)


def credible_coverage(post: Posterior, theta_true, level: float = 0.9) -> np.ndarray:
    """Per row, the fraction of the relevant components whose true value lies in q's central
    ``level`` interval [q_(1−level)/2, q_(1+level)/2] (exact for the atom + head mixture:
    covered iff P(θ_j < x) ≤ (1 + level)/2 and P(θ_j ≤ x) ≥ (1 − level)/2). Relevant: on a
    shifted row the component of its kind; on a nominal row every component (then the
    fraction of intervals that contain nominal)."""
    t = _theta(post, theta_true)
    lo, hi = (1 - level) / 2, (1 + level) / 2
    covered = np.zeros(t.shape, dtype=bool)
    for j in range(t.shape[1]):
        x = t[:, j]
        covered[:, j] = (_mixture_cdf(post, j, x, True) <= hi + 1e-12) & (
            _mixture_cdf(post, j, x, False) >= lo - 1e-12
        )
    kind = _true_kind(post, t)
    own = covered[np.arange(post.n), np.maximum(kind - 1, 0)].astype(float)
    return np.where(kind > 0, own, covered.mean(1))


def neg_log_q(post: Posterior, theta_true) -> np.ndarray:
    """−log q(θ_true) per row: −log P(kind) − log q(parameter | kind), the parameter term a
    probability for the delay (steps) and a density in log-scale for a scale (nats)."""
    t = _theta(post, theta_true)
    kind = _true_kind(post, t)
    out = -np.log(np.maximum(post.p_kind[np.arange(post.n), kind], 1e-300))
    for j, k in enumerate(post.components):
        rows = kind == j + 1
        if not rows.any():
            continue
        if k == "action_delay":
            K = post.delay_probs.shape[1]
            idx = np.clip(np.rint(t[rows, j]).astype(int), 1, K) - 1
            out[rows] -= np.log(np.maximum(post.delay_probs[rows, idx], 1e-300))
        else:
            y = np.log(t[rows, j])[:, None]
            mu, s, w = post.scale_mu[k][rows], post.scale_sigma[k][rows], post.scale_w[k][rows]
            dens = (w * np.exp(-0.5 * ((y - mu) / s) ** 2) / (s * np.sqrt(2 * np.pi))).sum(1)
            out[rows] -= np.log(np.maximum(dens, 1e-300))
    return out


def time_to_identify(kinds_over_time, true_kind: str, onset: int, known: Sequence[str] = ()):
    """Steps from ``onset`` until the most probable kind is ``true_kind`` and stays so to the
    end of the trace: ``t* − onset`` for the first row t* ≥ onset from which every row reads
    ``true_kind``; NaN if the last row does not. ``kinds_over_time``: ``[T]`` (one episode, row
    t = step index t) or ``[T, N]`` (N episodes of equal length) kind names. ``known`` (e.g.
    ``post.dyn_kinds``): a ``true_kind`` outside it is a one-line error."""
    from epistrap.envs.perturbations import kinds

    names = tuple(known) or ("nominal", *kinds("dynamics"))
    if true_kind not in names:
        raise EpistrapError(f"true_kind={true_kind!r}: unknown kind (one of {', '.join(names)})")
    k = np.asarray(kinds_over_time, dtype=object)
    single = k.ndim == 1
    k = k.reshape(len(k), -1)
    ok = k[int(onset) :] == true_kind
    out = np.full(k.shape[1], np.nan)
    for i in range(k.shape[1]):
        if len(ok) and ok[-1, i]:
            bad = np.flatnonzero(~ok[:, i])
            out[i] = 0 if not len(bad) else bad[-1] + 1
    return float(out[0]) if single else out


def sigma_theta_from_belief(post: Posterior) -> np.ndarray:
    """A belief-based σ_θ ∈ [0, 1] for κ (paper Sec. 2.2's σ_θ, measured): 1 − P(nominal)."""
    return 1.0 - post.p_nominal


def measured_sigma_s_inputs(post: Posterior) -> dict[str, np.ndarray]:
    """What σ_s (paper Eq. sigma_s) needs, measured by the belief instead of given:
    ``masked_count`` E|M_t| = Σ_d P(d hidden), ``po`` = E|M_t| / d, ``delay_steps`` E[τ_t] =
    P(action_delay)·E[k | action_delay], and ``p_hidden [N, d]`` (for a per-dim selection)."""
    masked = post.p_hidden.sum(1)
    delay = np.zeros(post.n)
    if "action_delay" in post.dyn_kinds and post.delay_probs.shape[1]:
        steps = np.arange(1, post.delay_probs.shape[1] + 1)
        delay = post.p_of("action_delay") * (post.delay_probs * steps).sum(1)
    d = max(post.p_hidden.shape[1], 1)
    return {
        "masked_count": masked,
        "po": masked / d,
        "delay_steps": delay,
        "p_hidden": post.p_hidden,
    }


def summary_columns(post: Posterior) -> dict[str, np.ndarray]:
    """Column name -> per-env values, for trace.csv / episodes.csv. For the shipped Walker2d
    belief: ``belief_p_nominal``, ``belief_kind`` (most probable dynamics kind),
    ``belief_kind_prob``,
    ``belief_p_<kind>`` per dynamics kind, ``belief_<scale>_mean`` / ``belief_<scale>_std``
    (given that kind, on the original scale: a ratio to nominal) per scale kind,
    ``belief_delay_mode`` / ``belief_delay_mean`` (given action_delay, steps),
    ``belief_delay_expected`` (E[τ_t], unconditional), ``belief_obs_kind``, ``belief_p_obs_<kind>``
    per observation kind, ``belief_masked_max`` (max_d P(d hidden)), ``belief_masked_expected``
    (E|M_t|), ``belief_sigma_theta`` (1 − P(nominal))."""
    cols: dict[str, np.ndarray] = {
        "belief_p_nominal": post.p_nominal,
        "belief_kind": post.kind,
        "belief_kind_prob": post.p_kind.max(1),
    }
    for k in post.components:
        cols[f"belief_p_{k}"] = post.p_of(k)
    for k in post.scale_mean:
        cols[f"belief_{k}_mean"] = post.scale_mean[k]
        cols[f"belief_{k}_std"] = post.scale_std[k]
    if post.delay_probs.shape[1]:
        steps = np.arange(1, post.delay_probs.shape[1] + 1)
        cols["belief_delay_mode"] = steps[np.argmax(post.delay_probs, 1)]
        cols["belief_delay_mean"] = (post.delay_probs * steps).sum(1)
    sigma_s = measured_sigma_s_inputs(post)
    cols["belief_delay_expected"] = sigma_s["delay_steps"]
    cols["belief_obs_kind"] = np.asarray(post.obs_kinds, dtype=object)[
        np.argmax(post.p_obs_kind, 1)
    ]
    for i, o in enumerate(post.obs_kinds):
        cols[f"belief_p_obs_{o}"] = post.p_obs_kind[:, i]
    cols["belief_masked_max"] = post.p_hidden.max(1) if post.p_hidden.shape[1] else np.zeros(post.n)
    cols["belief_masked_expected"] = sigma_s["masked_count"]
    cols["belief_sigma_theta"] = sigma_theta_from_belief(post)
    return cols
