"""Risk cost R_risk of the safety-constrained agent (paper Sec. 3, Table 1; issue #10).

Computed from the *true* state (``info["privileged"]["qpos"]``), never from what the agent
observes, so a masked or noisy sensor cannot hide a near-fall from the cost. Per step, for each
bounded coordinate k (torso height, torso pitch) with healthy range (lo_k, hi_k) and margin w_k:

    c_k = clip(1 - min(q_k - lo_k, hi_k - q_k) / w_k, 0, 1),      c_t = max_k c_k

(0 well inside the range, rising linearly to 1 at the bound). A fall (termination) costs
``fall_cost`` instead: with the default 1/(1-γ) = 100 for γ = 0.99, terminating is never
cheaper than staying at the bound for the rest of a discounted horizon, so the constrained
agent cannot escape its cost by falling.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from epistrap.utils import EpistrapError


def _get(risk: Any, key: str):
    """A field of ``env.risk``: a RiskConfig, its DictConfig or :func:`plain_risk`'s dict, always
    composed from the schema (never a checkpoint's stored config), so no default here."""
    return risk[key] if isinstance(risk, dict) else getattr(risk, key)


def validate_risk(risk: Any) -> None:
    for name in ("z", "angle"):
        idx = int(_get(risk, f"{name}_index"))
        if idx < 0:
            continue
        lo, hi = (float(v) for v in _get(risk, f"{name}_range"))
        if lo >= hi:
            raise EpistrapError(f"env.risk.{name}_range={[lo, hi]}: need low < high")
        if float(_get(risk, f"{name}_margin")) <= 0:
            raise EpistrapError(
                f"env.risk.{name}_margin={_get(risk, f'{name}_margin')}: must be > 0"
            )
    if float(_get(risk, "fall_cost")) < 0:
        raise EpistrapError(f"env.risk.fall_cost={_get(risk, 'fall_cost')}: must be >= 0")


def plain_risk(risk: Any) -> Any:
    """``env.risk`` as a plain dict (a DictConfig as is otherwise): the cost reads it every env
    step, and each DictConfig read goes through omegaconf's value resolution."""
    from omegaconf import OmegaConf

    return OmegaConf.to_container(risk, resolve=True) if OmegaConf.is_config(risk) else risk


def margin_cost(qpos: np.ndarray, risk: Any) -> np.ndarray:
    """Margin cost in [0, 1] of true positions ``qpos [..., nq]`` (module doc)."""
    qpos = np.asarray(qpos, dtype=np.float64)
    cost = np.zeros(qpos.shape[:-1])
    for name in ("z", "angle"):
        idx = int(_get(risk, f"{name}_index"))
        if idx < 0:
            continue
        lo, hi = (float(v) for v in _get(risk, f"{name}_range"))
        q = qpos[..., idx]
        room = np.minimum(q - lo, hi - q)
        cost = np.maximum(cost, np.clip(1.0 - room / float(_get(risk, f"{name}_margin")), 0.0, 1.0))
    return cost


def step_cost(qpos: np.ndarray, terminated, risk: Any) -> np.ndarray:
    """c_t: the margin cost, or ``fall_cost`` where the step terminated the episode."""
    c = margin_cost(qpos, risk)
    return np.where(np.asarray(terminated, dtype=bool), float(_get(risk, "fall_cost")), c)


class RiskCost(gym.Wrapper):
    """Trainer side only: ``info["cost"]`` = c_t of this step, from the privileged channel the
    inner :class:`~epistrap.envs.stressors.PrivilegedChannel` filled, and ``info["nominal"]`` =
    1.0 while no stressor half is in force (before onset, or a stressor-free episode) — the rows
    the training-time κ ensemble may be fitted on.

    With gymnasium's same-step autoreset the vector env replaces a finished episode's info by
    its reset info; so ``reset`` reports the cost of the step that ended the previous episode
    (the fall is charged to the transition that fell)."""

    def __init__(self, env: gym.Env, risk: Any):
        super().__init__(env)
        validate_risk(risk)
        self.risk = plain_risk(risk)
        self._last = (0.0, 1.0)

    @staticmethod
    def _nominal(priv: dict) -> float:
        on = bool(priv.get("onset_active", False))
        shifted = bool(priv.get("theta")) or bool(priv.get("observation"))
        return float(not (on and shifted))

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        info = dict(info)
        info["cost"], info["nominal"] = self._last
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        priv = info["privileged"]
        cost = float(step_cost(priv["qpos"], terminated, self.risk))
        info = dict(info)
        info["cost"], info["nominal"] = cost, self._nominal(priv)
        self._last = (cost, info["nominal"])
        return obs, reward, terminated, truncated, info
