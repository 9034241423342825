"""gymnasium ids for the four conditions of each env's default ``combined`` stressor:
``epistrap/Walker2d-C1-v0`` ... ``epistrap/Ant-C4-v0`` (onset 50, 1 masked joint angle, 1-step
action delay), registered by ``import epistrap``. Only gymnasium is imported here (the entry
point, :func:`epistrap.envs.registry.make_condition_env`, loads MuJoCo when an id is made)."""

from __future__ import annotations

from epistrap.contracts import CONDITIONS

ENV_NAMES = {"walker2d": "Walker2d", "hopper": "Hopper", "halfcheetah": "HalfCheetah", "ant": "Ant"}


def register_envs() -> None:
    import gymnasium as gym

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
