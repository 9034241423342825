"""The stressors' common clock: ``t`` counts steps since reset, ``level`` is the schedule's λ_t
(:mod:`epistrap.envs.schedules`), ``active`` is λ_t > 0 (the timing convention of
:mod:`epistrap.envs.stressors`)."""

from __future__ import annotations

import gymnasium as gym

from epistrap.envs.schedules import Schedule


class _Clocked(gym.Wrapper):
    """Counts steps since reset; ``level`` is the schedule's λ_t (epistrap.envs.schedules: the
    step schedule's 1[t >= onset] unless one is attached) and ``active`` is λ_t > 0."""

    def __init__(self, env: gym.Env, onset: int):
        super().__init__(env)
        self.onset = int(onset)
        self.t = 0
        self.schedule: Schedule = Schedule(self.onset)

    @property
    def level(self) -> float:
        return self.schedule.level(self.t)

    @property
    def active(self) -> bool:
        return self.level > 0.0

    def _privileged(self, info: dict) -> dict:
        return info.setdefault("privileged", {"theta": {}, "observation": {}})
