"""Any importable callable as an agent (``agent_source=callable:MODULE:FUNCTION``).

``MODULE`` is imported (it must be on ``sys.path``), ``FUNCTION`` (dots reach into it:
``Class.build``) is called with those of ``observation_space``, ``action_space`` and
``gym_id`` that its signature names (all three if it takes ``**kwargs``), and must return an
object of the protocol (:mod:`epistrap.policy.protocol`). Its id is ``callable-`` + 8 hex of
the sha1 of the spec and the module's source file; the κ cache key holds the full hash (a
module without a source file is not cached).
"""

from __future__ import annotations

import hashlib
import importlib
import inspect

from epistrap.policy.protocol import EnvInfo, LoadedAgent, check_agent
from epistrap.utils import EpistrapError


def resolve(spec: str, who: str):
    """The callable ``MODULE:FUNCTION`` names, and its module."""
    mod_name, sep, attr = spec.rpartition(":")
    if not sep or not mod_name or not attr:
        raise EpistrapError(f"{who}: expected callable:MODULE:FUNCTION (e.g. mypkg.agents:make)")
    try:
        module = importlib.import_module(mod_name)
    except ImportError as e:
        raise EpistrapError(f"{who}: cannot import {mod_name} ({e})") from None
    fn = module
    for part in attr.split("."):
        fn = getattr(fn, part, None)
        if fn is None:
            raise EpistrapError(f"{who}: module {mod_name} has no {attr}")
    if not callable(fn):
        raise EpistrapError(f"{who}: {attr} in {mod_name} is a {type(fn).__name__}, not callable")
    return fn, module


def call_kwargs(fn, env: EnvInfo) -> dict:
    offered = {
        "observation_space": env.observation_space,
        "action_space": env.action_space,
        "gym_id": env.gym_id,
    }
    try:
        params = inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return {}
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return offered
    return {k: v for k, v in offered.items() if k in params}


def identity(spec: str, module) -> str | None:
    """sha1 of the spec and the module's source (None when it has no source file)."""
    try:
        src = inspect.getsourcefile(module)
        data = open(src, "rb").read() if src else None
    except (OSError, TypeError):
        data = None
    if data is None:
        return None
    return hashlib.sha1(spec.encode() + b"\0" + data).hexdigest()


def load(rest: str, env: EnvInfo, deterministic: bool = True) -> LoadedAgent:
    """``rest`` of ``callable:MODULE:FUNCTION`` -> the agent it returns."""
    who = f"agent_source=callable:{rest}"
    fn, module = resolve(rest, who)
    agent = check_agent(fn(**call_kwargs(fn, env)), who)
    sha = identity(rest, module)
    aid = f"callable-{(sha or hashlib.sha1(rest.encode()).hexdigest())[:8]}"
    return LoadedAgent(agent, aid, None if sha is None else f"callable:{sha}", f"callable:{rest}")
