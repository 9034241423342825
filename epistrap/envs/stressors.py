"""Stressors as plain gymnasium wrappers (paper Sec. 1.2; docs/architecture.md).

Timing convention (one for every wrapper): ``t`` counts ``step`` calls since ``reset`` (t = 0 at
reset). The observation o_t returned after t steps is perturbed iff ``t >= onset``; the action a_t
passed to the t-th step (0-based) meets perturbed dynamics iff ``t >= onset``. Before onset the
env is exactly nominal.

Ground truth for the evaluator goes to ``info["privileged"]`` (see :class:`PrivilegedChannel`);
the agent-facing pipeline (TorchRL's GymWrapper) never reads ``info``.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np


class _Clocked(gym.Wrapper):
    """Counts steps since reset; ``active`` is true from step index ``onset`` on."""

    def __init__(self, env: gym.Env, onset: int):
        super().__init__(env)
        self.onset = int(onset)
        self.t = 0

    @property
    def active(self) -> bool:
        return self.t >= self.onset

    def _privileged(self, info: dict) -> dict:
        return info.setdefault("privileged", {"theta": {}, "observation": {}})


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
    """Applies ``perturb`` to every observation o_t with t >= onset."""

    name = "observation"

    def perturb(self, obs: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def on_reset(self, seed: int | None) -> None:
        """Per-episode state; RNGs are the wrapper's own so the base env's RNG (initial states)
        is untouched and paired episodes across conditions start identically."""

    def observe_nominal(self, obs: np.ndarray) -> None:
        """Called with every pre-onset observation (history for stuck/delay)."""

    def _out(self, obs: np.ndarray, info: dict) -> np.ndarray:
        if self.active:
            obs = self.perturb(np.array(obs, copy=True))
        else:
            self.observe_nominal(obs)
        self._privileged(info)["observation"][self.name] = self.describe_truth()
        return obs

    def describe_truth(self) -> Any:
        return True

    def reset(self, *, seed=None, options=None):
        self.t = 0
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
        obs[self.dims] = 0.0
        return obs

    def describe_truth(self):
        return {"masked_dims": self.dims.tolist(), "active": self.active}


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
        shape = obs[idx].shape
        obs[idx] = obs[idx] + self._rng.normal(0.0, self.std, size=shape).astype(obs.dtype)
        return obs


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
        dropped = dims[self._rng.random(dims.shape[0]) < self.prob]
        obs[dropped] = 0.0
        self._last_dropped = dropped.tolist()
        return obs

    def describe_truth(self):
        return {"dropped_dims": list(self._last_dropped) if self.active else []}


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
        obs[self.dims] = self._held
        return obs


class ObservationDelay(_ObservationStressor):
    """From onset on the agent sees o_{t-steps} (pre-onset history; o_0 repeated if t < steps)."""

    name = "obs_delay"

    def __init__(self, env: gym.Env, steps: int, onset: int):
        super().__init__(env, onset)
        self.steps = int(steps)
        self._hist: deque = deque(maxlen=self.steps + 1)

    def on_reset(self, seed):
        self._hist.clear()

    def _push(self, obs):
        if not self._hist:
            self._hist.extend([np.array(obs, copy=True)] * (self.steps + 1))
        else:
            self._hist.append(np.array(obs, copy=True))

    def observe_nominal(self, obs):
        self._push(obs)

    def perturb(self, obs):
        self._push(obs)
        return np.array(self._hist[0], copy=True)


# --------------------------------------------------------------------- dynamics half


class _DynamicsStressor(_Clocked):
    """Applies a model change before the first step with index >= onset; reset restores nominal."""

    name = "dynamics"

    def __init__(self, env: gym.Env, onset: int):
        super().__init__(env, onset)
        self._applied = False

    @property
    def model(self) -> mujoco.MjModel:
        return self.env.unwrapped.model

    def apply(self) -> None:
        """Write perturbed values (absolute: nominal x scale, never cumulative)."""

    def restore(self) -> None:
        """Write nominal values back."""

    def truth(self) -> dict:
        return {}

    def reset(self, **kwargs):
        self.t = 0
        if self._applied:
            self.restore()
            self._applied = False
        obs, info = self.env.reset(**kwargs)
        self._privileged(info)["theta"].update(self.truth())
        return obs, info

    def step(self, action):
        if self.active and not self._applied:
            self.apply()
            self._applied = True
        action = self.transform_action(action)
        obs, reward, terminated, truncated, info = self.env.step(action)
        theta = self.truth()  # what was in force for this step (before the clock moves on)
        self.t += 1
        self._privileged(info)["theta"].update(theta)
        return obs, reward, terminated, truncated, info

    def transform_action(self, action):
        return action


class ActionDelay(_DynamicsStressor):
    """Actuators respond ``steps`` steps late from onset on: the action applied at t >= onset is
    a_{t-steps}. The FIFO holds the real action history, so the first ``steps`` post-onset steps
    re-apply the last pre-onset actions; history from before t = 0 is zeros."""

    name = "action_delay"

    def __init__(self, env: gym.Env, steps: int, onset: int):
        super().__init__(env, onset)
        self.steps = int(steps)
        self._fifo: deque = deque(maxlen=max(self.steps, 1))
        self._zero = np.zeros(env.action_space.shape, dtype=env.action_space.dtype)

    def reset(self, **kwargs):
        self._fifo.clear()
        self._fifo.extend([self._zero.copy()] * self.steps)
        return super().reset(**kwargs)

    def transform_action(self, action):
        if self.steps == 0:
            return action
        applied = self._fifo[0] if self.active else action
        self._fifo.append(np.array(action, copy=True))
        return applied

    def truth(self):
        return {"action_delay": self.steps if self.active else 0}


class BodyMassScale(_DynamicsStressor):
    """Body mass and inertia x ``scale``; derived constants via mj_setConst on a scratch MjData
    (never the env's data, whose state must stay untouched)."""

    name = "mass"

    def __init__(self, env: gym.Env, body: str, scale: float, onset: int):
        super().__init__(env, onset)
        self.body_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, body)
        if self.body_id < 0:
            raise ValueError(f"unknown body {body!r}")
        self.body, self.scale = body, float(scale)
        self._mass0 = float(self.model.body_mass[self.body_id])
        self._inertia0 = self.model.body_inertia[self.body_id].copy()
        self._scratch = mujoco.MjData(self.model)

    def _write(self, k: float) -> None:
        self.model.body_mass[self.body_id] = self._mass0 * k
        self.model.body_inertia[self.body_id] = self._inertia0 * k
        mujoco.mj_setConst(self.model, self._scratch)

    def apply(self):
        self._write(self.scale)

    def restore(self):
        self._write(1.0)

    def truth(self):
        return {f"mass_{self.body}": float(self.model.body_mass[self.body_id])}


class FrictionScale(_DynamicsStressor):
    """Sliding friction of *every* geom x ``scale``: MuJoCo uses the max over a contact pair, so
    scaling only the floor would do nothing while the feet keep theirs."""

    name = "friction"

    def __init__(self, env: gym.Env, scale: float, onset: int):
        super().__init__(env, onset)
        self.scale = float(scale)
        self._friction0 = self.model.geom_friction[:, 0].copy()

    def apply(self):
        self.model.geom_friction[:, 0] = self._friction0 * self.scale

    def restore(self):
        self.model.geom_friction[:, 0] = self._friction0

    def truth(self):
        return {"friction_scale": self.scale if self._applied else 1.0}


class GearScale(_DynamicsStressor):
    """Actuator gear x ``scale`` (a weakened joint); ``actuators`` empty = all."""

    name = "gear"

    def __init__(self, env: gym.Env, scale: float, actuators: Sequence[int] | None, onset: int):
        super().__init__(env, onset)
        self.scale = float(scale)
        nu = self.model.nu
        self.idx = np.arange(nu) if not actuators else np.asarray(list(actuators), dtype=int)
        self._gear0 = self.model.actuator_gear[self.idx, 0].copy()

    def apply(self):
        self.model.actuator_gear[self.idx, 0] = self._gear0 * self.scale

    def restore(self):
        self.model.actuator_gear[self.idx, 0] = self._gear0

    def truth(self):
        return {"gear": self.model.actuator_gear[self.idx, 0].tolist()}


class GravityScale(_DynamicsStressor):
    """Gravity vector x ``scale``."""

    name = "gravity"

    def __init__(self, env: gym.Env, scale: float, onset: int):
        super().__init__(env, onset)
        self.scale = float(scale)
        self._g0 = self.model.opt.gravity.copy()

    def apply(self):
        self.model.opt.gravity[:] = self._g0 * self.scale

    def restore(self):
        self.model.opt.gravity[:] = self._g0

    def truth(self):
        return {"gravity": self.model.opt.gravity.tolist()}
