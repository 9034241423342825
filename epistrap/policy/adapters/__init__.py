"""Adapters from other agents to the protocol (:mod:`epistrap.policy.protocol`), selected by
``agent_source=KIND:SPEC`` (``epistrap evaluate`` / ``multirun``; docs/protocol.md):

- ``sb3:MODEL.zip[+STATS.pkl|+none]`` (:mod:`.sb3`): a Stable-Baselines3 / sb3-contrib model,
  id ``sb3-<8 hex of the zip's sha1>``;
- ``torchrl:MODULE.pt`` (:mod:`.torchrl_module`): a TorchRL policy module saved with
  ``torch.save``, id ``torchrl-<8 hex>``;
- ``callable:MODULE:FUNCTION`` (:mod:`.python_callable`): a function returning an agent, id
  ``callable-<8 hex>``.

epistrap's own checkpoints (``checkpoint=``) go through :mod:`.checkpoint`; as an
``agent_source`` they are ``checkpoint:NAME`` (a shipped name, ``NAME@SEED`` or a path), so one
multirun axis can hold every agent: ``agent_source=checkpoint:nominal,sb3:ppo.zip``.
"""

from __future__ import annotations

import importlib

from epistrap.policy.protocol import EnvInfo, LoadedAgent
from epistrap.utils import EpistrapError

#: KIND -> module with ``load(spec, env, deterministic) -> LoadedAgent``
SOURCES = {
    "sb3": "epistrap.policy.adapters.sb3",
    "torchrl": "epistrap.policy.adapters.torchrl_module",
    "callable": "epistrap.policy.adapters.python_callable",
    "checkpoint": "epistrap.policy.adapters.checkpoint",  # read by evaluate, never load_source
}


def split_source(value: str) -> tuple[str, str]:
    """``"KIND:SPEC"`` -> ``(KIND, SPEC)``; a one-line error for anything else."""
    kind, sep, spec = str(value).partition(":")
    if not sep or kind not in SOURCES or not spec.strip():
        raise EpistrapError(
            f"agent_source={value}: expected {', '.join(k + ':...' for k in SOURCES)} "
            "(sb3:MODEL.zip, torchrl:MODULE.pt, callable:MODULE:FUNCTION, checkpoint:NAME)"
        )
    return kind, spec


def load_source(value: str, env: EnvInfo, deterministic: bool = True) -> LoadedAgent:
    """The agent an ``agent_source`` value names, checked against ``env``'s spaces."""
    kind, spec = split_source(value)
    return importlib.import_module(SOURCES[kind]).load(spec, env, deterministic)
