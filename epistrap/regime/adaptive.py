"""Regime-specific behaviour at run time (``regime=adaptive``; paper Table 1, Eq. π_DIS).

- Low: the task policy's action.
- Transition (balanced): among K candidates — the policy's action and K−1 Gaussian
  perturbations of it (std ``dis_noise / 2``) — the one with the largest expected information
  gain about the dynamics under the online ensemble, at full scale.
- High (Dynamics Information-Seeking, "limp mode"): the same choice with std ``dis_noise``,
  then scaled by ``limp_scale`` towards the centre of the action box (smaller torques).

The regime acted on at step t is the one κ gave at step t−1 (κ_t needs o_{t+1}).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from epistrap.regime.selector import HIGH, LOW, TRANSITION


class DISController:
    """``choose(actions [N, a], regime [N], score) -> (executed actions, dis [N] bool)``;
    ``score(candidates [N, a]) -> [N]`` is the expected IG of each env's candidate."""

    def __init__(self, regime_cfg: Any, low: np.ndarray, high: np.ndarray, seed: int = 0):
        # a RegimeConfig or its composed DictConfig (never a checkpoint's stored config): the
        # defaults are RegimeConfig's alone
        self.k = int(regime_cfg.dis_candidates)
        self.noise = float(regime_cfg.dis_noise)
        self.limp = float(regime_cfg.limp_scale)
        self.low, self.high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
        self.centre = (self.low + self.high) / 2
        self.rng = np.random.default_rng([int(seed), 7411])

    def candidates(self, actions: np.ndarray, regime: np.ndarray, eps=None) -> np.ndarray:
        """``[K, N, a]``: candidate 0 is the policy's action; std by regime (0 in Low).
        ``eps`` ``[K-1, N, a]``: the standard normal draws (default: this controller's)."""
        std = np.where(
            regime == HIGH, self.noise, np.where(regime == TRANSITION, self.noise / 2, 0.0)
        )
        if eps is None:
            eps = self.rng.standard_normal((self.k - 1, *actions.shape))
        cand = actions[None] + eps * std[None, :, None]
        return np.clip(np.concatenate([actions[None], cand]), self.low, self.high)

    def choose(
        self, actions: np.ndarray, regime: np.ndarray, score: Callable[[np.ndarray], np.ndarray]
    ) -> tuple[np.ndarray, np.ndarray]:
        actions = np.asarray(actions, dtype=np.float64)
        regime = np.asarray(regime, dtype=np.int64)
        act = actions.copy()
        on = regime != LOW
        if not on.any() or self.k < 2:
            if self.k < 2:  # K = 1: the policy's action, limp in High
                act[regime == HIGH] = self.centre + self.limp * (act[regime == HIGH] - self.centre)
            return act.astype(np.float32), regime == HIGH
        cand = self.candidates(actions, regime)
        ig = np.stack([score(c) for c in cand])  # [K, N]
        best = np.argmax(ig, axis=0)
        chosen = cand[best, np.arange(len(best))]
        act[on] = chosen[on]
        high = regime == HIGH
        act[high] = self.centre + self.limp * (act[high] - self.centre)
        return act.astype(np.float32), on
