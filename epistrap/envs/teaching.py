"""Trainer-side teaching signals: which steps an expert's actions are a target for (#36).

:class:`GearShifted` marks the steps whose actuators run at a weakened gear, the half that a
policy trained on it alone walks in (3,326 on the paper grid's gear x0.6) while every randomised
PPO recipe fell there in every episode. The distilling trainer (:mod:`epistrap.rl.distil`)
clones that specialist's actions on exactly these steps. Like :class:`~epistrap.envs.risk.RiskCost`
it is a training signal next to the reward, never a policy input: ``StripPrivileged`` lets the
one scalar through, the policy reads ``observation`` only.

:class:`SensingShifted` marks the steps where what the policy sees is missing or stale — an
observation stressor in force, or actions applied with a delay — the halves (masks, 2-3-step
delays) a gear specialist widened by PPO had not learnt, where an earlier randomised policy walks
(the distilling trainer's second expert, ``distil.other_on=sensing``).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from epistrap.utils import EpistrapError


class _ShiftCount(gym.Wrapper):
    """``info[KEY]`` = how many steps in a row, this one included, :meth:`_shifted` held: 0
    before onset and in unshifted episodes, 1 at the first shifted step. A count rather than a
    flag: a trainer may skip the first steps of a shift, where no policy on observations can know
    of it yet.

    With gymnasium's same-step autoreset a finished episode's info is replaced by the reset's,
    so ``reset`` reports the value of the step that ended the previous episode (as RiskCost)."""

    KEY = ""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self._count = 0.0

    def _shifted(self, info: dict) -> bool:  # pragma: no cover - abstract
        raise NotImplementedError

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        info = dict(info)
        info[self.KEY], self._count = self._count, 0.0
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = dict(info)
        self._count = self._count + 1.0 if self._shifted(info) else 0.0
        info[self.KEY] = self._count
        return obs, reward, terminated, truncated, info


class GearShifted(_ShiftCount):
    """``info["gear_shifted"]``: the steps in a row that ran with some actuator's gear at most
    ``gear_below`` x its nominal value (read from the model, as the dynamics stressor wrote it
    before the step)."""

    KEY = "gear_shifted"

    def __init__(self, env: gym.Env, gear_below: float):
        super().__init__(env)
        if not 0.0 < float(gear_below) <= 1.0:
            raise EpistrapError(f"gear_below={gear_below!r}: expected a ratio in (0, 1]")
        self.gear_below = float(gear_below)
        # nominal, as built: the stressors write the model only once an episode runs
        self._gear0 = np.array(self.env.unwrapped.model.actuator_gear[:, 0], copy=True)

    def _shifted(self, info: dict) -> bool:
        ratio = self.env.unwrapped.model.actuator_gear[:, 0] / self._gear0
        return bool(ratio.min() <= self.gear_below + 1e-9)


class SensingShifted(_ShiftCount):
    """``info["sensing_shifted"]``: the steps in a row that ran with an observation stressor in
    force (level > 0) or an action delay of at least one step, read from ``info["privileged"]``
    as the stressors filled it (so it must wrap them, inside ``StripPrivileged``)."""

    KEY = "sensing_shifted"

    def _shifted(self, info: dict) -> bool:
        privileged = info["privileged"]
        seen = privileged.get("observation", {}).values()
        hidden = any(bool(v.get("active")) and float(v.get("level", 1.0)) > 0 for v in seen)
        return hidden or int(privileged.get("theta", {}).get("action_delay", 0)) > 0
