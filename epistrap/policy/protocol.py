"""The agent protocol: what ``epistrap evaluate`` (the driver, κ pre-training) needs from an agent.

An agent is any object with

- ``reset(n_envs: int)``: start a batch of ``n_envs`` fresh episodes (its recurrent state, if any,
  back to its initial value); ``reset(mask: np.ndarray[bool] [N])``: restart the episodes of the
  envs where ``mask`` is True, keeping the others;
- ``act(obs: np.ndarray [N, obs_dim]) -> np.ndarray [N, act_dim]``: one action per env of the
  batch, from the agent-facing (possibly stressed) observation; the agent carries whatever
  recurrent state it has between calls;

and, optionally,

- ``memory() -> np.ndarray [N, H] | None``: its recurrent state after the last ``act`` (what the
  epistemic-gap probe reads; absent or None -> the ``epistemic_gap_*`` columns are NaN);
- ``deterministic`` (a bool attribute): the evaluator sets it to ``cfg.deterministic`` before the
  first ``reset`` (greedy actions when True, sampled when False); an agent without it is run as
  it is;
- ``seed(seeds: list[int])``: called before ``reset(n_envs)`` with one int per env, equal for the
  envs of one episode under C1..C4, so a sampling agent can draw paired noise.

Nothing here imports torch: adapters (:mod:`epistrap.policy.adapters`) wrap epistrap checkpoints,
Stable-Baselines3 models, TorchRL modules and Python callables into this protocol. The page
``docs/protocol.md`` says the same with examples.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from epistrap.utils import EpistrapError


@runtime_checkable
class Agent(Protocol):
    """The two required methods (``memory``, ``deterministic`` and ``seed`` are optional)."""

    def reset(self, n_envs_or_mask) -> None: ...

    def act(self, obs: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class EnvInfo:
    """What an adapter may check an agent against: the env's id and its (nominal) spaces."""

    gym_id: str
    observation_space: Any
    action_space: Any

    @property
    def obs_shape(self) -> tuple:
        return tuple(self.observation_space.shape)

    @property
    def act_shape(self) -> tuple:
        return tuple(self.action_space.shape)


@dataclass
class LoadedAgent:
    """An agent with its identity: ``agent_id`` goes to the files' ``agent`` column,
    ``cache_key`` into the κ pre-training cache key (None: no cache), ``source`` to summary.json."""

    agent: Any
    agent_id: str
    cache_key: str | None
    source: str


def is_agent(obj) -> bool:
    """Whether ``obj`` has the protocol's required methods."""
    return callable(getattr(obj, "act", None)) and callable(getattr(obj, "reset", None))


def check_agent(obj, who: str):
    """``obj`` if it is an agent, else a one-line error naming what it is."""
    if not is_agent(obj):
        raise EpistrapError(
            f"{who} gave a {type(obj).__name__}, not an agent: expected an object with "
            "reset(n_envs) and act(obs) -> actions (docs/protocol.md)"
        )
    return obj


def shape_error(who: str, obs_shape, act_shape, env: EnvInfo) -> EpistrapError:
    """The one-line error of an agent built for other spaces, naming both shapes."""
    return EpistrapError(
        f"{who} takes observations of shape {tuple(obs_shape)} and gives actions of shape "
        f"{tuple(act_shape)}, but env {env.gym_id} has observations {env.obs_shape} and "
        f"actions {env.act_shape}"
    )


def set_deterministic(agent, deterministic: bool) -> None:
    """Greedy or sampled actions, for agents that have the ``deterministic`` attribute."""
    if hasattr(agent, "deterministic"):
        agent.deterministic = bool(deterministic)


def start_batch(agent, n_envs: int, seeds=None) -> None:
    """Start ``n_envs`` fresh episodes (``seed(seeds)`` first, where the agent has it)."""
    seed = getattr(agent, "seed", None)
    if seeds is not None and callable(seed):
        seed([int(s) for s in seeds])
    agent.reset(int(n_envs))


def act_batch(agent, obs: np.ndarray, act_dim: int) -> np.ndarray:
    """``agent.act(obs)`` as an array of shape [N, act_dim] (a one-line error otherwise); an
    ndarray of the right shape is passed through unchanged."""
    act = agent.act(obs)
    if not isinstance(act, np.ndarray):
        act = np.asarray(act, dtype=np.float64)
    if act.shape != (len(obs), int(act_dim)):
        raise EpistrapError(
            f"agent {type(agent).__name__}: act(obs of shape {tuple(np.shape(obs))}) returned "
            f"actions of shape {act.shape}, expected {(len(obs), int(act_dim))}"
        )
    return act


def agent_memory(agent, n_envs: int) -> np.ndarray | None:
    """The agent's ``memory()`` as [N, H] (None when it has none)."""
    fn = getattr(agent, "memory", None)
    if not callable(fn):
        return None
    mem = fn()
    if mem is None:
        return None
    if not isinstance(mem, np.ndarray):
        mem = np.asarray(mem, dtype=np.float64)
    if mem.ndim != 2 or mem.shape[0] != int(n_envs):
        raise EpistrapError(
            f"agent {type(agent).__name__}: memory() returned shape {mem.shape}, expected "
            f"({int(n_envs)}, H)"
        )
    return mem


def restart_mask(n_envs_or_mask) -> np.ndarray | None:
    """``reset``'s argument: a bool mask [N] (returned as one), or None for ``reset(n_envs)``."""
    arr = np.asarray(n_envs_or_mask)
    if arr.ndim == 1 and arr.dtype == bool:
        return arr
    if arr.ndim == 0 and arr.dtype.kind in "iu" and int(arr) >= 0:
        return None
    raise EpistrapError(
        f"reset({n_envs_or_mask!r}): expected a number of envs or a bool mask over the batch"
    )
