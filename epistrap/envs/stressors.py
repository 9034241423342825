"""Stressors as plain gymnasium wrappers (paper Sec. 1.2; docs/architecture.md).

Timing convention (one for every wrapper): ``t`` counts ``step`` calls since ``reset`` (t = 0 at
reset). The observation o_t returned after t steps is perturbed iff ``t >= onset``; the action a_t
passed to the t-th step (0-based) meets perturbed dynamics iff ``t >= onset``. Before onset the
env is exactly nominal.

Ground truth for the evaluator goes to ``info["privileged"]`` (see :class:`PrivilegedChannel`);
the agent-facing pipeline (TorchRL's GymWrapper) never reads ``info``.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from epistrap.envs.clock import _Clocked
from epistrap.envs.dynamics_stressors import (
    ActionDelay,
    BodyMassScale,
    FrictionScale,
    GearScale,
    GravityScale,
    _DynamicsStressor,
)
from epistrap.envs.schedules import blend


class PrivilegedChannel(_Clocked):
    """Innermost wrapper: records the true (unperturbed) state before any observation stressor.

    ``info["privileged"]`` = {state, qpos, qvel, vx, t, onset_active, theta: {...},
    observation: {...}}; dynamics wrappers fill ``theta`` with the true parameters in force,
    observation wrappers fill ``observation`` with what they hide.
    """

    def _fill(self, obs: np.ndarray, info: dict) -> dict:
        data = self.env.unwrapped.data
        info["privileged"] = {
            "state": np.array(obs, copy=True),
            "qpos": data.qpos.copy(),
            "qvel": data.qvel.copy(),
            "vx": float(data.qvel[0]),
            "t": self.t,
            "onset_active": self.active,
            "theta": {},
            "observation": {},
        }
        return info

    def reset(self, **kwargs):
        self.t = 0
        obs, info = self.env.reset(**kwargs)
        return obs, self._fill(obs, info)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.t += 1
        return obs, reward, terminated, truncated, self._fill(obs, info)


# ------------------------------------------------------------------ observation half


class _ObservationStressor(_Clocked):
    """Applies ``perturb`` to every observation o_t with λ_t > 0 (t >= onset by default); the
    wrappers read ``self.level`` for the strength in force (schedules.py)."""

    name = "observation"

    def perturb(self, obs: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def on_reset(self, seed: int | None) -> None:
        """Per-episode state; RNGs are the wrapper's own so the base env's RNG (initial states)
        is untouched and paired episodes across conditions start identically."""

    def observe_nominal(self, obs: np.ndarray) -> None:
        """Called with every unperturbed observation (history for stuck/delay)."""

    def _out(self, obs: np.ndarray, info: dict) -> np.ndarray:
        if self.active:
            obs = self.perturb(np.array(obs, copy=True))
        else:
            self.observe_nominal(obs)
        self._privileged(info)["observation"][self.name] = self.describe_truth()
        return obs

    def describe_truth(self) -> Any:
        return {"active": self.active, "level": self.level}

    def reset(self, *, seed=None, options=None):
        self.t = 0
        self.schedule.reset(seed)
        self.on_reset(seed)
        obs, info = self.env.reset(seed=seed, options=options)
        return self._out(obs, info), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.t += 1
        return self._out(obs, info), reward, terminated, truncated, info


class MaskObservation(_ObservationStressor):
    """Selected dims read 0 (a failed sensor, paper C2 "hidden joint angles")."""

    name = "mask"

    def __init__(self, env: gym.Env, dims: Sequence[int], onset: int):
        super().__init__(env, onset)
        self.dims = np.asarray(list(dims), dtype=int)

    def perturb(self, obs):
        # λ < 1 (a ramp): the sensor fades, reading (1 - λ) x its value
        obs[self.dims] = blend(obs[self.dims], 0.0, min(self.level, 1.0))
        return obs

    def describe_truth(self):
        return {"masked_dims": self.dims.tolist(), "active": self.active, "level": self.level}


class GaussianNoise(_ObservationStressor):
    """Independent N(0, std^2) noise on each selected dim (all dims when ``dims`` is empty)."""

    name = "noise"

    def __init__(self, env: gym.Env, std: float, dims: Sequence[int] | None, onset: int):
        super().__init__(env, onset)
        self.std = float(std)
        self.dims = None if not dims else np.asarray(list(dims), dtype=int)
        self._rng = np.random.default_rng()

    def on_reset(self, seed):
        if seed is not None:
            self._rng = np.random.default_rng([int(seed), 0x5EED])

    def perturb(self, obs):
        idx = slice(None) if self.dims is None else self.dims
        shape, std = obs[idx].shape, self.std * self.level
        obs[idx] = obs[idx] + self._rng.normal(0.0, std, size=shape).astype(obs.dtype)
        return obs

    def describe_truth(self):
        return {"std": self.std * self.level if self.active else 0.0, "level": self.level}


class DropSensors(_ObservationStressor):
    """Each selected dim independently reads 0 with probability ``prob`` at every step."""

    name = "drop"

    def __init__(self, env: gym.Env, prob: float, dims: Sequence[int] | None, onset: int):
        super().__init__(env, onset)
        self.prob = float(prob)
        self.dims = None if not dims else np.asarray(list(dims), dtype=int)
        self._rng = np.random.default_rng()
        self._last_dropped: list[int] = []

    def on_reset(self, seed):
        if seed is not None:
            self._rng = np.random.default_rng([int(seed), 0xD209])

    def perturb(self, obs):
        dims = np.arange(obs.shape[0]) if self.dims is None else self.dims
        dropped = dims[self._rng.random(dims.shape[0]) < self.prob * min(self.level, 1.0)]
        obs[dropped] = 0.0
        self._last_dropped = dropped.tolist()
        return obs

    def describe_truth(self):
        prob = self.prob * min(self.level, 1.0)
        dropped = list(self._last_dropped) if self.active else []
        return {"dropped_dims": dropped, "prob": prob, "level": self.level}


class StuckSensors(_ObservationStressor):
    """Selected dims freeze at their last pre-onset reading (a stuck encoder)."""

    name = "stuck"

    def __init__(self, env: gym.Env, dims: Sequence[int], onset: int):
        super().__init__(env, onset)
        self.dims = np.asarray(list(dims), dtype=int)
        self._held: np.ndarray | None = None

    def on_reset(self, seed):
        self._held = None

    def observe_nominal(self, obs):
        self._held = np.array(obs[self.dims], copy=True)

    def perturb(self, obs):
        if self._held is None:  # onset == 0: nothing seen yet, freeze the first reading
            self._held = np.array(obs[self.dims], copy=True)
        obs[self.dims] = blend(obs[self.dims], self._held, min(self.level, 1.0))
        return obs

    def describe_truth(self):
        return {"stuck_dims": self.dims.tolist(), "active": self.active, "level": self.level}


class ObservationDelay(_ObservationStressor):
    """From onset on the agent sees o_{t-k} with k = round(λ_t x steps) (pre-onset history; o_0
    repeated if t < k)."""

    name = "obs_delay"

    def __init__(self, env: gym.Env, steps: int, onset: int):
        super().__init__(env, onset)
        self.steps = int(steps)
        self._hist: deque = deque(maxlen=self.steps + 1)

    @property
    def steps_in_force(self) -> int:
        return int(round(self.level * self.steps))

    def on_reset(self, seed):
        self._hist = deque(maxlen=math.ceil(self.schedule.max_level * self.steps) + 1)

    def _push(self, obs):
        if not self._hist:
            self._hist.extend([np.array(obs, copy=True)] * self._hist.maxlen)
        else:
            self._hist.append(np.array(obs, copy=True))

    def observe_nominal(self, obs):
        self._push(obs)

    def perturb(self, obs):
        self._push(obs)
        return np.array(self._hist[-1 - self.steps_in_force], copy=True)

    def describe_truth(self):
        return {"obs_delay": self.steps_in_force if self.active else 0, "level": self.level}


__all__ = [  # the dynamics half lives in dynamics_stressors.py, re-exported here
    "ActionDelay", "BodyMassScale", "DropSensors", "FrictionScale", "GaussianNoise", "GearScale",
    "GravityScale", "MaskObservation", "ObservationDelay", "PrivilegedChannel", "StuckSensors",
    "_Clocked",
    "_DynamicsStressor",
]  # fmt: skip
