"""The dynamics half of the stressors (θ shifts) as gymnasium wrappers; the timing convention,
the privileged channel and the schedules are those of :mod:`epistrap.envs.stressors` (which
re-exports every class here, so ``stressors.BodyMassScale`` keeps working; the clock is
:mod:`epistrap.envs.clock`)."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence

import gymnasium as gym
import mujoco
import numpy as np

from epistrap.envs.clock import _Clocked
from epistrap.envs.schedules import blend


class _DynamicsStressor(_Clocked):
    """Puts the model change of level λ_t in force before each step's action (the step schedule:
    once, before the first step with index >= onset); reset restores nominal."""

    name = "dynamics"

    def __init__(self, env: gym.Env, onset: int):
        super().__init__(env, onset)
        self._written = 0.0  # the level whose values the model holds (0 = nominal)

    @property
    def model(self) -> mujoco.MjModel:
        return self.env.unwrapped.model

    def apply_level(self, level: float) -> None:
        """Write the values of level λ (absolute: nominal + λ (target - nominal), never
        cumulative); λ = 0 writes nominal back."""

    def truth(self) -> dict:
        return {}

    def reset(self, **kwargs):
        self.t = 0
        self.schedule.reset(kwargs.get("seed"))
        if self._written != 0.0:
            self.apply_level(0.0)
            self._written = 0.0
        obs, info = self.env.reset(**kwargs)
        self._privileged(info)["theta"].update(self.truth())
        return obs, info

    def step(self, action):
        level = self.level
        if level != self._written:
            self.apply_level(level)
            self._written = level
        action = self.transform_action(action)
        obs, reward, terminated, truncated, info = self.env.step(action)
        theta = self.truth()  # what was in force for this step (before the clock moves on)
        self.t += 1
        self._privileged(info)["theta"].update(theta)
        return obs, reward, terminated, truncated, info

    def transform_action(self, action):
        return action


class ActionDelay(_DynamicsStressor):
    """Actuators respond k_t = round(λ_t x steps) steps late: the action applied at step t is
    a_{t-k_t} (the step schedule: a_{t-steps} from onset on). The FIFO holds the real action
    history, so the first post-onset steps re-apply the last pre-onset actions; history from
    before t = 0 is zeros."""

    name = "action_delay"

    def __init__(self, env: gym.Env, steps: int, onset: int):
        super().__init__(env, onset)
        self.steps = int(steps)
        self._fifo: deque = deque(maxlen=max(self.steps, 1))
        self._zero = np.zeros(env.action_space.shape, dtype=env.action_space.dtype)

    @property
    def steps_in_force(self) -> int:
        return int(round(self.level * self.steps))

    def reset(self, **kwargs):
        longest = math.ceil(self.schedule.max_level * self.steps)
        self._fifo = deque([self._zero.copy()] * longest, maxlen=max(longest, 1))
        return super().reset(**kwargs)

    def transform_action(self, action):
        if self.steps == 0:
            return action
        k = self.steps_in_force
        applied = self._fifo[-k] if k > 0 else action
        self._fifo.append(np.array(action, copy=True))
        return applied

    def truth(self):
        return {"action_delay": self.steps_in_force}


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

    def apply_level(self, level):
        self._write(blend(1.0, self.scale, level))

    def truth(self):
        return {f"mass_{self.body}": float(self.model.body_mass[self.body_id])}


class FrictionScale(_DynamicsStressor):
    """Sliding friction of *every* geom x ``scale``: MuJoCo uses the max over a contact pair, so
    scaling only the floor would do nothing while the feet keep theirs."""

    name = "friction"

    def __init__(self, env: gym.Env, scale: float, onset: int):
        super().__init__(env, onset)
        self.scale, self.factor = float(scale), 1.0
        self._friction0 = self.model.geom_friction[:, 0].copy()

    def apply_level(self, level):
        self.factor = blend(1.0, self.scale, level)
        self.model.geom_friction[:, 0] = self._friction0 * self.factor

    def truth(self):
        return {"friction_scale": self.factor}


class GearScale(_DynamicsStressor):
    """Actuator gear x ``scale`` (a weakened joint); ``actuators`` empty = all."""

    name = "gear"

    def __init__(self, env: gym.Env, scale: float, actuators: Sequence[int] | None, onset: int):
        super().__init__(env, onset)
        self.scale = float(scale)
        nu = self.model.nu
        self.idx = np.arange(nu) if not actuators else np.asarray(list(actuators), dtype=int)
        self._gear0 = self.model.actuator_gear[self.idx, 0].copy()

    def apply_level(self, level):
        self.model.actuator_gear[self.idx, 0] = self._gear0 * blend(1.0, self.scale, level)

    def truth(self):
        return {"gear": self.model.actuator_gear[self.idx, 0].tolist()}


class GravityScale(_DynamicsStressor):
    """Gravity vector x ``scale``."""

    name = "gravity"

    def __init__(self, env: gym.Env, scale: float, onset: int):
        super().__init__(env, onset)
        self.scale = float(scale)
        self._g0 = self.model.opt.gravity.copy()

    def apply_level(self, level):
        self.model.opt.gravity[:] = self._g0 * blend(1.0, self.scale, level)

    def truth(self):
        return {"gravity": self.model.opt.gravity.tolist()}
