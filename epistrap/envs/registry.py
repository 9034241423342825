"""Entry point of the registered ``epistrap/<Env>-C<k>-v0`` ids (see :mod:`epistrap.gym_ids`):
``gymnasium.make("epistrap/Walker2d-C4-v0")`` after ``import epistrap``."""

from __future__ import annotations

from omegaconf import OmegaConf

from epistrap.envs.make import make_env
from epistrap.gym_ids import ENV_NAMES, register_envs  # noqa: F401  (re-exported)
from epistrap.paths import conf_dir


def _load(group: str, name: str):
    cfg = OmegaConf.load(conf_dir() / group / f"{name}.yaml")
    cfg.pop("defaults", None)
    return cfg


def make_condition_env(
    env: str = "walker2d", condition: str = "C4", stressor: str = "combined", **overrides
):
    """``overrides`` patch the stressor (e.g. ``gym.make(id, onset=100)``)."""
    stressor_cfg = _load("stressor", stressor)
    for k, v in overrides.items():
        stressor_cfg[k] = v
    return make_env(_load("env", env), stressor_cfg, condition)
