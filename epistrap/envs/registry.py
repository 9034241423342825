"""gymnasium ids for the four conditions of each env's default `combined` stressor:
``epistrap/Walker2d-C1-v0`` ... ``epistrap/Ant-C4-v0`` (onset 50, 1 masked joint angle,
1-step action delay). Usable as ``gymnasium.make("epistrap/Walker2d-C4-v0")`` after
``import epistrap.envs``."""

from __future__ import annotations

import gymnasium as gym
from omegaconf import OmegaConf

from epistrap.envs.make import CONDITIONS, make_env
from epistrap.paths import conf_dir

ENV_NAMES = {"walker2d": "Walker2d", "hopper": "Hopper", "halfcheetah": "HalfCheetah", "ant": "Ant"}


def _load(group: str, name: str):
    cfg = OmegaConf.load(conf_dir() / group / f"{name}.yaml")
    cfg.pop("defaults", None)
    return cfg


def make_condition_env(env: str = "walker2d", condition: str = "C4", stressor: str = "combined", **overrides):
    """Entry point of the registered ids; ``overrides`` patch the stressor (e.g. onset=100)."""
    stressor_cfg = _load("stressor", stressor)
    for k, v in overrides.items():
        stressor_cfg[k] = v
    return make_env(_load("env", env), stressor_cfg, condition)


def register_envs() -> None:
    for key, title in ENV_NAMES.items():
        for cond in CONDITIONS:
            env_id = f"epistrap/{title}-{cond}-v0"
            if env_id in gym.registry:
                continue
            gym.register(
                id=env_id,
                entry_point="epistrap.envs.registry:make_condition_env",
                kwargs={"env": key, "condition": cond},
                disable_env_checker=True,
            )
