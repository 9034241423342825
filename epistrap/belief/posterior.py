"""The posterior q_t(θ) of a batch of envs at one step, as plain arrays (paper Sec. 5.1–5.2).

Every field has a leading env axis ``N``; :func:`stack` concatenates posteriors of several
steps along it (rows of a trace), so every function of :mod:`epistrap.belief.metrics` works on
one step or on a whole trace.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np


@dataclass
class Posterior:
    """q_t(θ) for N envs.

    - ``dyn_kinds`` / ``p_kind [N, D]``: P(dynamics kind), ``p_nominal [N]`` = its first column;
    - ``delay_probs [N, K]``: P(delay = k + 1 steps | kind action_delay) (K = 0 without delays);
    - ``scale_w``, ``scale_mu``, ``scale_sigma``: per scale kind ``[N, C]`` the mixture on
      log-scale given that kind; ``scale_mean`` / ``scale_std`` per kind ``[N]``: its mean and
      standard deviation on the original scale (a ratio to nominal);
    - ``obs_kinds`` / ``p_obs_kind [N, O]``: P(observation kind);
    - ``p_hidden [N, d]``: P(dim d is hidden, i.e. masked).
    """

    dyn_kinds: tuple[str, ...]
    obs_kinds: tuple[str, ...]
    p_kind: np.ndarray
    p_nominal: np.ndarray
    delay_probs: np.ndarray
    p_obs_kind: np.ndarray
    p_hidden: np.ndarray
    scale_w: dict[str, np.ndarray] = field(default_factory=dict)
    scale_mu: dict[str, np.ndarray] = field(default_factory=dict)
    scale_sigma: dict[str, np.ndarray] = field(default_factory=dict)
    scale_mean: dict[str, np.ndarray] = field(default_factory=dict)
    scale_std: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.p_kind)

    @property
    def components(self) -> tuple[str, ...]:
        return self.dyn_kinds[1:]

    @property
    def kind(self) -> np.ndarray:
        """The most probable dynamics kind per env (str array)."""
        return np.asarray(self.dyn_kinds, dtype=object)[np.argmax(self.p_kind, axis=1)]

    def p_of(self, kind: str) -> np.ndarray:
        return self.p_kind[:, self.dyn_kinds.index(kind)]


def _lognormal_moments(w, mu, sigma) -> tuple[np.ndarray, np.ndarray]:
    """Mean and std of Σ_c w_c LogNormal(μ_c, σ_c²) (rows of ``[N, C]`` arrays)."""
    m1 = (w * np.exp(mu + 0.5 * sigma**2)).sum(-1)
    m2 = (w * np.exp(2 * mu + 2 * sigma**2)).sum(-1)
    return m1, np.sqrt(np.maximum(m2 - m1**2, 0.0))


def _softmax(z: np.ndarray) -> np.ndarray:
    z = z - z.max(-1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(-1, keepdims=True)


def from_outputs(spec, outs: dict) -> Posterior:
    """Head outputs of :class:`~epistrap.belief.model.BeliefNet` at one step (``[N, ...]``
    tensors or arrays) -> :class:`Posterior`."""
    o = {
        k: tuple(np.asarray(t, dtype=np.float64) for t in v)
        if isinstance(v, tuple)
        else np.asarray(v, dtype=np.float64)
        for k, v in outs.items()
    }
    n = len(o["dyn_kind"])
    p_kind = _softmax(o["dyn_kind"])
    post = Posterior(
        dyn_kinds=tuple(spec.dyn_kinds),
        obs_kinds=tuple(spec.obs_kinds),
        p_kind=p_kind,
        p_nominal=p_kind[:, 0].copy(),
        delay_probs=_softmax(o["delay"]) if "delay" in o else np.zeros((n, 0)),
        p_obs_kind=_softmax(o["obs_kind"]) if "obs_kind" in o else np.ones((n, 1)),
        p_hidden=1 / (1 + np.exp(-o["hidden"])) if "hidden" in o else np.zeros((n, spec.obs_dim)),
    )
    for k in spec.scale_kinds:
        if f"scale_{k}" not in o:
            continue
        w, mu, ls = o[f"scale_{k}"]
        post.scale_w[k], post.scale_mu[k], post.scale_sigma[k] = _softmax(w), mu, np.exp(ls)
        post.scale_mean[k], post.scale_std[k] = _lognormal_moments(
            post.scale_w[k], mu, post.scale_sigma[k]
        )
    return post


def stack(posts: list[Posterior]) -> Posterior:
    """Concatenate posteriors (same belief) along the env axis."""
    first = posts[0]
    kw = {}
    for f in fields(Posterior):
        v = getattr(first, f.name)
        if isinstance(v, dict):
            kw[f.name] = {k: np.concatenate([getattr(p, f.name)[k] for p in posts]) for k in v}
        elif isinstance(v, np.ndarray):
            kw[f.name] = np.concatenate([getattr(p, f.name) for p in posts])
        else:
            kw[f.name] = v
    return Posterior(**kw)


def select(post: Posterior, rows) -> Posterior:
    """The posterior of a subset of rows (a bool mask or indices)."""
    kw = {}
    for f in fields(Posterior):
        v = getattr(post, f.name)
        if isinstance(v, dict):
            kw[f.name] = {k: a[rows] for k, a in v.items()}
        elif isinstance(v, np.ndarray):
            kw[f.name] = v[rows]
        else:
            kw[f.name] = v
    return Posterior(**kw)
