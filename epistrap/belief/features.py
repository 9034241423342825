"""The belief's inputs (paper Sec. 5.1: a belief from the history of observations and actions
alone). :data:`INPUT_FIELDS` is everything it reads: the observation o_t the agent gets and the
action a_{t−1} sent before it; nothing of ``info`` (``tests/test_belief.py`` checks this).

Per row t the raw feature vector is, in this order:

- o_t;
- o_t − o_{t−1} (0 at t = 0): a dynamics shift shows in how the state moves, not where it is;
- 1[o_t,d == 0] per dim: a masked sensor reads exactly 0.0, a live one almost never does;
- a_{t−1}, …, a_{t−L} (``action_lags`` L; zeros before t = 0): an L-step window makes a delay of
  up to L steps a comparison of the response with each past action, not a memory task;
- 1[t == 0].

The same :func:`assemble` builds the features of a whole padded batch (training) and of one
step of a streaming batch (:class:`FeatureState`), so the two cannot drift apart. The network
normalises them with statistics of its training data (``epistrap/belief/model.py``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

#: what the belief reads: the agent's observation and its previous action, nothing else
INPUT_FIELDS = ("observation", "prev_action")


@dataclass(frozen=True)
class FeatureSpec:
    obs_dim: int
    act_dim: int
    action_lags: int = 4
    delta: bool = True
    zero_flags: bool = True

    @property
    def dim(self) -> int:
        d = self.obs_dim
        return (
            d * (1 + int(self.delta) + int(self.zero_flags)) + self.act_dim * self.action_lags + 1
        )

    def to_dict(self) -> dict:
        return asdict(self)


def assemble(fs: FeatureSpec, obs, prev_obs, act_hist, first) -> np.ndarray:
    """Raw features ``[..., fs.dim]`` from o_t ``[..., d]``, o_{t−1} ``[..., d]`` (any value
    where ``first``), the last L actions ``[..., L, a]`` (a_{t−1} first) and ``first`` ``[...]``."""
    obs = np.asarray(obs, dtype=np.float32)
    first = np.asarray(first, dtype=bool)
    parts = [obs]
    if fs.delta:
        parts.append(np.where(first[..., None], 0.0, obs - np.asarray(prev_obs, np.float32)))
    if fs.zero_flags:
        parts.append((obs == 0.0).astype(np.float32))
    hist = np.asarray(act_hist, dtype=np.float32)
    parts.append(hist.reshape(*hist.shape[:-2], fs.act_dim * fs.action_lags))
    parts.append(first[..., None].astype(np.float32))
    return np.concatenate(parts, axis=-1).astype(np.float32)


def episode_features(fs: FeatureSpec, obs: np.ndarray, act: np.ndarray) -> np.ndarray:
    """Features ``[T, dim]`` of one episode: ``obs[t]`` = o_t, ``act[t]`` = a_t (the action sent
    after o_t; the last row's is unused)."""
    T = len(obs)
    prev_obs = np.concatenate([obs[:1], obs[:-1]], 0)
    hist = np.zeros((T, fs.action_lags, fs.act_dim), dtype=np.float32)
    for lag in range(1, fs.action_lags + 1):
        if lag < T:
            hist[lag:, lag - 1] = act[: T - lag]
    first = np.zeros(T, dtype=bool)
    first[0] = True
    return assemble(fs, obs, prev_obs, hist, first)


class FeatureState:
    """Per-env history of a streaming batch: o_{t−1}, the last L actions, whether t = 0."""

    def __init__(self, fs: FeatureSpec, n: int):
        self.fs = fs
        self.reset(n)

    def reset(self, n: int) -> None:
        self.n = int(n)
        self.prev_obs = np.zeros((self.n, self.fs.obs_dim), dtype=np.float32)
        self.hist = np.zeros((self.n, self.fs.action_lags, self.fs.act_dim), dtype=np.float32)
        self.first = np.ones(self.n, dtype=bool)

    def reset_envs(self, mask: np.ndarray) -> None:
        self.prev_obs[mask] = 0.0
        self.hist[mask] = 0.0
        self.first[mask] = True

    def step(self, obs: np.ndarray, prev_action: np.ndarray) -> np.ndarray:
        """Features of o_t given a_{t−1} (ignored where the env is at t = 0: no action yet)."""
        obs = np.asarray(obs, dtype=np.float32).reshape(self.n, self.fs.obs_dim)
        a = np.asarray(prev_action, dtype=np.float32).reshape(self.n, self.fs.act_dim)
        a = np.where(self.first[:, None], 0.0, a)
        if self.fs.action_lags:
            self.hist = np.concatenate([a[:, None], self.hist[:, :-1]], axis=1)
            self.hist[self.first] = 0.0
        x = assemble(self.fs, obs, self.prev_obs, self.hist, self.first)
        self.prev_obs = obs.copy()
        self.first = np.zeros(self.n, dtype=bool)
        return x
