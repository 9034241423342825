"""The paper's Figure-1 toy: a 1-D wheeled robot whose joint belief b(s, θ) is tractable exactly.

Answering "where am I?" (s) and "what is the fault?" (θ) at once: the robot moves on a grid of
``n_cells`` cells; commanded velocities are scaled by a hidden wheel efficiency η and, from
``onset`` on, applied ``delay`` steps late; slip adds ±1-cell noise; a noisy position sensor
reports the cell and, from onset on, drops its reading with probability ``p_drop``. At onset
η jumps from ``nominal_eta`` to ``nominal_eta − shift``. Dynamics and sensor model: see
``toy_belief.py``; ``make_filter()`` returns the exact filter for this env (knowing the model
and the onset, not the true shift or delay), so ``I(s; θ | b_t)`` is exact.

Observation ``[reading / (n_cells − 1), valid]`` (both 0 when the reading is dropped).
Actions: ``Discrete(2·max_speed + 1)`` (command = index − max_speed) or, with ``continuous=True``,
``Box(−max_speed, max_speed, (1,))`` (clipped). Reward ``−|s − goal| / (n_cells − 1)``.
Truncates after ``max_steps``. Ground truth in ``info["privileged"]`` (stressors.py's layout:
``state``, ``t``, ``onset_active``, ``theta`` = the θ in force from now on, ``observation``).
Timing as in ``stressors.py``: step index t meets the shifted dynamics iff t ≥ onset; the
observation returned after t steps is perturbed iff t ≥ onset.
"""

from __future__ import annotations

from collections.abc import Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from epistrap.envs.toy_belief import (
    ToyBeliefFilter,
    displacement_offsets,
    displacement_pmf,
    sensor_likelihood,
)
from epistrap.utils import EpistrapError


class ToyRobotEnv(gym.Env):
    metadata = {"render_modes": ["ansi"], "render_fps": 4}

    def __init__(
        self,
        n_cells: int = 41,
        etas: Sequence[float] = (1.0, 0.75, 0.5),
        max_delay: int = 3,
        nominal_eta: float = 1.0,
        onset: int = 40,
        shift: float = 0.0,
        delay: int = 0,
        p_drop: float = 0.0,
        sensor_std: float = 1.0,
        p_slip: float = 0.1,
        max_speed: int = 2,
        init_spread: int = 3,
        continuous: bool = False,
        max_steps: int = 150,
        goal: int | None = None,
        render_mode: str | None = None,
    ):
        self.n_cells, self.onset, self.max_steps = int(n_cells), int(onset), int(max_steps)
        self.etas, self.nominal_eta = tuple(float(e) for e in etas), float(nominal_eta)
        self.max_delay, self.delay, self.shift = int(max_delay), int(delay), float(shift)
        self.p_drop, self.sensor_std, self.p_slip = float(p_drop), float(sensor_std), float(p_slip)
        self.max_speed, self.continuous = int(max_speed), bool(continuous)
        self.eta_post = self.nominal_eta - self.shift
        self._check()
        self.goal = int(goal) if goal is not None else (3 * self.n_cells) // 4
        c = self.n_cells // 2
        self.init_cells = np.arange(max(0, c - init_spread), min(self.n_cells, c + init_spread + 1))
        self.render_mode = render_mode
        self.observation_space = spaces.Box(0.0, 1.0, shape=(2,), dtype=np.float32)
        if self.continuous:
            self.action_space = spaces.Box(
                -self.max_speed, self.max_speed, shape=(1,), dtype=np.float32
            )
        else:
            self.action_space = spaces.Discrete(2 * self.max_speed + 1)
        self._offsets = displacement_offsets(self.max_speed, max(max(self.etas), self.nominal_eta))
        self._L = sensor_likelihood(self.n_cells, self.sensor_std)
        self.s, self.t, self._reading = 0, 0, None
        self._actions: list = []

    def _check(self) -> None:
        if self.n_cells < 2:
            raise EpistrapError(f"toy robot n_cells must be >= 2, got {self.n_cells}")
        if not any(np.isclose(self.etas, self.nominal_eta)):
            raise EpistrapError(
                f"toy robot nominal_eta={self.nominal_eta} is not in etas={self.etas}"
            )
        if not any(np.isclose(self.etas, self.eta_post)):
            raise EpistrapError(
                f"toy robot shift={self.shift} gives eta={self.eta_post:g}, not in etas={self.etas}"
            )
        if not 0 <= self.delay <= self.max_delay:
            raise EpistrapError(
                f"toy robot delay must be in [0, {self.max_delay}], got {self.delay}"
            )
        for name, p in (("p_drop", self.p_drop), ("p_slip", self.p_slip)):
            if not 0 <= p <= 1:
                raise EpistrapError(f"toy robot {name} must be in [0, 1], got {p}")

    # ------------------------------------------------------------------ model parts
    def command(self, action) -> float:
        """Action -> commanded velocity (cells/step)."""
        if self.continuous:
            return float(
                np.clip(
                    np.asarray(action, dtype=np.float64).reshape(-1)[0],
                    -self.max_speed,
                    self.max_speed,
                )
            )
        return float(int(action) - self.max_speed)

    def make_filter(self) -> ToyBeliefFilter:
        """The exact joint filter for this env's model (θ grid = etas × {0 … max_delay})."""
        return ToyBeliefFilter(
            self.n_cells,
            self.etas,
            range(self.max_delay + 1),
            self.nominal_eta,
            self.onset,
            self.p_slip,
            self.sensor_std,
            self.init_cells,
            self.max_speed,
        )

    @property
    def active(self) -> bool:
        return self.t >= self.onset

    def _observe(self):
        """Sample a reading of the current cell; dropped (None) w.p. p_drop once t >= onset."""
        if self.active and self.np_random.random() < self.p_drop:
            self._reading = None
            return np.zeros(2, dtype=np.float32)
        self._reading = int(self.np_random.choice(self.n_cells, p=self._L[:, self.s]))
        return np.array([self._reading / (self.n_cells - 1), 1.0], dtype=np.float32)

    def _info(self, applied: float = 0.0) -> dict:
        return {
            "reading": self._reading,
            "privileged": {
                "state": int(self.s),
                "t": self.t,
                "onset_active": self.active,
                "applied_command": applied,
                "theta": {
                    "eta": self.eta_post if self.active else self.nominal_eta,
                    "action_delay": self.delay if self.active else 0,
                },
                "observation": {
                    "p_drop": self.p_drop if self.active else 0.0,
                    "dropped": self._reading is None,
                },
            },
        }

    # -------------------------------------------------------------------- gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.s = int(self.np_random.choice(self.init_cells))
        self.t, self._actions = 0, []
        return self._observe(), self._info()

    def step(self, action):
        cmd = self.command(action)
        self._actions.append(cmd)
        src = self.t - self.delay if self.active else self.t
        applied = self._actions[src] if src >= 0 else 0.0  # history before t = 0 is zeros
        eta = self.eta_post if self.active else self.nominal_eta
        pmf = displacement_pmf(np.array([eta * applied]), self.p_slip, self._offsets)[0]
        k = int(self.np_random.choice(self._offsets, p=pmf))
        self.s = int(np.clip(self.s + k, 0, self.n_cells - 1))
        self.t += 1
        obs = self._observe()
        reward = -abs(self.s - self.goal) / (self.n_cells - 1)
        truncated = self.t >= self.max_steps
        return obs, float(reward), False, truncated, self._info(applied)

    def render(self):
        if self.render_mode != "ansi":
            return None
        row = ["."] * self.n_cells
        row[self.goal] = "G"
        row[self.s] = "R"
        return "".join(row) + f"  t={self.t} reading={self._reading}"
