"""Ensemble inputs ``[o_t; acc_t; a_t]`` and targets ``Δo_t`` (paper Eqs. MSE_ensemble and acc).

``acc_t = o_t − 2 o_{t−1} + o_{t−2}`` (Eq. acc): the second difference that a 1-step action delay
phase-shifts, invisible in Δo alone. ``Δo_t = o_{t+1} − o_t``.

Missing history (t < 2) is edge-padded with the episode's first observation o_0: at t = 0 that is
o_t itself (o_{−1} = o_{−2} = o_0, so acc_0 = 0), at t = 1 it gives o_{−1} = o_0
(acc_1 = o_1 − o_0).
The batch function (pre-training) and the streaming ``FeatureHistory`` (online) use the same rule,
so the first two transitions of an episode look alike in both.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def acceleration(o_t: np.ndarray, o_tm1: np.ndarray, o_tm2: np.ndarray) -> np.ndarray:
    """Eq. (acc): ``acc_t = o_t − 2 o_{t−1} + o_{t−2}`` (element-wise, any leading shape)."""
    return o_t - 2.0 * o_tm1 + o_tm2


def episode_features(obs: np.ndarray, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One episode -> (inputs ``[T, 2·d_o + d_a]``, targets ``[T, d_o]``).

    ``obs`` is ``[T+1, d_o]`` (o_0 … o_T), ``actions`` is ``[T, d_a]`` (a_0 … a_{T−1}); if ``obs``
    has as many rows as ``actions`` the last action has no successor and is dropped.
    """
    obs = np.asarray(obs, dtype=np.float64)
    act = np.asarray(actions, dtype=np.float64)
    if obs.ndim == 1:
        obs = obs[:, None]
    if act.ndim == 1:
        act = act[:, None]
    T = min(len(act), len(obs) - 1)
    if T <= 0:
        return np.zeros((0, 2 * obs.shape[1] + act.shape[1])), np.zeros((0, obs.shape[1]))
    padded = np.concatenate(
        [obs[:1], obs[:1], obs[: T + 1]], axis=0
    )  # edge padding, see module doc
    o_t, o_tm1, o_tm2 = padded[2 : T + 2], padded[1 : T + 1], padded[0:T]
    inputs = np.concatenate([o_t, acceleration(o_t, o_tm1, o_tm2), act[:T]], axis=1)
    targets = obs[1 : T + 1] - obs[:T]
    return inputs, targets


def buffer_features(
    obs_episodes: Sequence[np.ndarray], act_episodes: Sequence[np.ndarray], limit: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Concatenate ``episode_features`` over episodes in order, keeping the first ``limit`` rows."""
    xs, ys, n = [], [], 0
    for o, a in zip(obs_episodes, act_episodes, strict=False):
        x, y = episode_features(o, a)
        xs.append(x)
        ys.append(y)
        n += len(x)
        if limit is not None and n >= limit:
            break
    if not xs:
        return np.zeros((0, 0)), np.zeros((0, 0))
    x, y = np.concatenate(xs), np.concatenate(ys)
    return (x[:limit], y[:limit]) if limit is not None else (x, y)


class FeatureHistory:
    """Streaming o_{t−1}, o_{t−2} for a batch of N envs (same edge padding as ``episode_features``).

    Call ``features(obs_t, a_t)`` once per step: it returns ``[o_t; acc_t; a_t]`` and then shifts
    the history. ``reset_env(i)`` marks env i as fresh, so its next observation fills both slots.
    """

    def __init__(self, n_envs: int, obs_dim: int):
        self.n_envs, self.obs_dim = int(n_envs), int(obs_dim)
        self.prev1 = np.zeros((self.n_envs, self.obs_dim))
        self.prev2 = np.zeros((self.n_envs, self.obs_dim))
        self.fresh = np.ones(self.n_envs, dtype=bool)

    def reset(self) -> None:
        self.fresh[:] = True

    def reset_env(self, i: int) -> None:
        self.fresh[i] = True

    def peek(self, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """``[o_t; acc_t; a_t]`` without shifting the history (e.g. to score candidate actions)."""
        obs = np.asarray(obs, dtype=np.float64).reshape(self.n_envs, self.obs_dim)
        actions = np.asarray(actions, dtype=np.float64).reshape(self.n_envs, -1)
        # a fresh env has no past: both history slots take o_t (acc_0 = 0)
        p1 = np.where(self.fresh[:, None], obs, self.prev1)
        p2 = np.where(self.fresh[:, None], obs, self.prev2)
        return np.concatenate([obs, acceleration(obs, p1, p2), actions], axis=1)

    def features(self, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """``peek``, then push o_t into the history."""
        out = self.peek(obs, actions)
        obs = out[:, : self.obs_dim]
        self.prev2 = np.where(self.fresh[:, None], obs, self.prev1)
        self.prev1 = obs.copy()
        self.fresh[:] = False
        return out
