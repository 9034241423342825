"""The trainer registry: ``@register_trainer("name")`` on a trainer class, ``agent.trainer=name``
on the command line (``epistrap/config/agent.py``); PPO registers ``ppo``, its variants theirs."""

from __future__ import annotations

from typing import Any

from epistrap.utils import EpistrapError

TRAINERS: dict[str, type] = {}


def register_trainer(name: str):
    """Class decorator: ``agent.trainer=name`` selects this trainer."""

    def deco(cls):
        TRAINERS[name] = cls
        return cls

    return deco


def trainer_class(agent_cfg: Any) -> type:
    name = agent_cfg.get("trainer") or "ppo"
    if name not in TRAINERS:
        raise EpistrapError(f"agent.trainer={name!r}: expected one of {', '.join(TRAINERS)}")
    return TRAINERS[name]
