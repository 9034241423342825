"""When a perturbation is in force, and how strongly: a *level* λ_t per step (paper Sec. 1.2 uses
a step at the onset; RWRL-style schedules are options beside it).

Every stressor wrapper reads ``λ_t = schedule.level(t)`` and puts its parameter in force as

    value_t = nominal + λ_t · (target − nominal)

so λ = 0 is nominal, λ = 1 is the configured perturbation (``scale``, ``steps``, ``std``, ``prob``,
a masked or stuck sensor) and the privileged channel reports ``value_t`` at every step. Kinds:

- ``step``: λ_t = 1[t ≥ onset] (the default; the paper's protocol).
- ``ramp``: λ_t = min(1, (t − onset + 1) / ramp_steps) from onset on; ``ramp_steps=0`` = step.
- ``intermittent``: on for ``on_steps``, off for ``off_steps``, repeating from onset on.
- ``drift``: a random walk λ_onset = 1, λ_{t+1} = clip(λ_t + N(0, drift_std²), low, high),
  seeded by the episode seed and the perturbation's place in its half, so the paired conditions
  (C3 and C4 for the dynamics half, C2 and C4 for the observation half) see the same walk.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from epistrap.utils import EpistrapError

SCHEDULE_KINDS = ("step", "ramp", "intermittent", "drift")


def _get(cfg: Any, key: str, default: Any) -> Any:
    if cfg is None:
        return default
    if hasattr(cfg, "get"):
        return cfg.get(key, default)
    return getattr(cfg, key, default)


class Schedule:
    """The step schedule: λ_t = 1 from ``onset`` on (paper Sec. 1.2)."""

    kind = "step"
    max_level = 1.0

    def __init__(self, onset: int):
        self.onset = int(onset)

    def reset(self, seed: int | None) -> None:
        """Per-episode state (drift's walk); the step schedule has none."""

    def level(self, t: int) -> float:
        return 1.0 if t >= self.onset else 0.0

    def suffix(self) -> str:
        """Appended to the perturbation's canonical name ('' for the step schedule)."""
        return ""


class Ramp(Schedule):
    kind = "ramp"

    def __init__(self, onset: int, ramp_steps: int):
        super().__init__(onset)
        self.ramp_steps = int(ramp_steps)

    def level(self, t):
        if t < self.onset:
            return 0.0
        if self.ramp_steps <= 0:
            return 1.0
        return min(1.0, (t - self.onset + 1) / self.ramp_steps)

    def suffix(self):
        return f"@ramp{self.ramp_steps}"


class Intermittent(Schedule):
    kind = "intermittent"

    def __init__(self, onset: int, on_steps: int, off_steps: int):
        super().__init__(onset)
        self.on_steps, self.off_steps = int(on_steps), int(off_steps)

    def level(self, t):
        if t < self.onset:
            return 0.0
        return 1.0 if (t - self.onset) % (self.on_steps + self.off_steps) < self.on_steps else 0.0

    def suffix(self):
        return f"@on{self.on_steps}off{self.off_steps}"


class Drift(Schedule):
    kind = "drift"

    def __init__(self, onset: int, std: float, low: float, high: float, stream: int = 0):
        super().__init__(onset)
        self.std, self.low, self.high, self.stream = float(std), float(low), float(high), stream
        self.max_level = max(self.high, 0.0)
        self._rng = np.random.default_rng([self.stream, 0xD21F7])
        self._levels: list[float] = []

    def reset(self, seed):
        if seed is not None:  # paired: same seed and stream -> same walk in every condition
            self._rng = np.random.default_rng([int(seed), 0xD21F7, self.stream])
        self._levels = [float(np.clip(1.0, self.low, self.high))]

    def level(self, t):
        if t < self.onset:
            return 0.0
        if not self._levels:
            self.reset(None)
        while len(self._levels) <= t - self.onset:
            step = self._rng.normal(0.0, self.std)
            self._levels.append(float(np.clip(self._levels[-1] + step, self.low, self.high)))
        return self._levels[t - self.onset]

    def suffix(self):
        return f"@drift{self.std:g}in{self.low:g}..{self.high:g}"


def validate_schedule(cfg: Any, key: str) -> None:
    """One-line EpistrapError naming ``key.schedule.<field>`` for a bad value."""
    kind = _get(cfg, "kind", "step")
    if kind not in SCHEDULE_KINDS:
        raise EpistrapError(
            f"{key}.schedule.kind={kind!r}: unknown schedule (expected one of "
            f"{', '.join(SCHEDULE_KINDS)})"
        )
    checks = {
        "ramp": [("ramp_steps", lambda v: int(v) >= 0, "must be >= 0")],
        "intermittent": [
            ("on_steps", lambda v: int(v) >= 1, "must be >= 1"),
            ("off_steps", lambda v: int(v) >= 0, "must be >= 0"),
        ],
        "drift": [("drift_std", lambda v: float(v) >= 0, "must be >= 0")],
    }
    for name, ok, why in checks.get(kind, []):
        value = _get(cfg, name, 0)
        if not ok(value):
            raise EpistrapError(f"{key}.schedule.{name}={value}: {why}")
    if kind == "drift":
        low, high = (float(v) for v in _get(cfg, "drift_bounds", [0.0, 2.0]))
        if not (low <= high and math.isfinite(low) and math.isfinite(high)):
            raise EpistrapError(
                f"{key}.schedule.drift_bounds=[{low:g}, {high:g}]: need finite low <= high"
            )


def make_schedule(cfg: Any, onset: int, stream: int = 0) -> Schedule:
    """The schedule a perturbation's ``schedule`` config asks for (None or absent = step)."""
    kind = _get(cfg, "kind", "step")
    if kind == "ramp":
        return Ramp(onset, _get(cfg, "ramp_steps", 0))
    if kind == "intermittent":
        return Intermittent(onset, _get(cfg, "on_steps", 50), _get(cfg, "off_steps", 50))
    if kind == "drift":
        low, high = _get(cfg, "drift_bounds", [0.0, 2.0])
        return Drift(onset, _get(cfg, "drift_std", 0.05), low, high, stream)
    return Schedule(onset)


def blend(nominal: float, target: float, level: float) -> float:
    """nominal + λ (target − nominal), exact at λ = 0 and λ = 1 (so the step schedule writes the
    very values it always did)."""
    if level == 0.0:
        return nominal
    if level == 1.0:
        return target
    return nominal + level * (target - nominal)
