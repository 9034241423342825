"""epistrap's own policies as protocol agents: :class:`RunnerAgent` wraps a
:class:`~epistrap.policy.runner.PolicyRunner` (its ``act``; its recurrent ``state`` for
``memory()``, concatenated exactly as the evaluator always did), and :func:`load` reads a
``checkpoint=`` value (a shipped name, ``NAME@SEED``, a ``.pt`` file or a run dir)."""

from __future__ import annotations

from functools import partial

import numpy as np
import torch

from epistrap.policy.protocol import EnvInfo, LoadedAgent, restart_mask


class RunnerAgent:
    """A protocol agent over a runner: ``make_runner(n, deterministic=..., seeds=...)`` builds
    a :class:`~epistrap.policy.runner.PolicyRunner`-like object (``act``, ``reset(envs)``,
    ``state``, ``n``) for a batch of n envs; ``paired``: pass :meth:`seed`'s seeds on (the
    runner then samples each env's action noise from its own generator)."""

    def __init__(self, make_runner, deterministic: bool = True, paired: bool = True):
        self.make_runner, self.paired = make_runner, paired
        self._deterministic = bool(deterministic)
        self._seeds: list[int] | None = None
        self.runner = None

    @classmethod
    def of_policy(cls, policy, deterministic: bool = True) -> RunnerAgent:
        """A loaded checkpoint (:class:`~epistrap.policy.load.Policy`) run by its own runner."""
        return cls(policy.runner, deterministic)

    @classmethod
    def of_actor(cls, actor, deterministic: bool = True) -> RunnerAgent:
        """A bare actor module that reads the observation alone (a TorchRL module file)."""
        from epistrap.policy.runner import PolicyRunner

        return cls(partial(PolicyRunner, actor), deterministic)

    @property
    def deterministic(self) -> bool:
        return self._deterministic

    @deterministic.setter
    def deterministic(self, value: bool) -> None:
        if bool(value) != self._deterministic:
            self._deterministic, self.runner = bool(value), None

    def seed(self, seeds) -> None:
        if self.paired:
            self._seeds, self.runner = [int(s) for s in seeds], None

    def reset(self, n_envs_or_mask) -> None:
        mask = restart_mask(n_envs_or_mask)
        if mask is not None:
            self.runner.reset(np.flatnonzero(mask))
            return
        n = int(n_envs_or_mask)
        if self.runner is not None and self.runner.n == n:
            self.runner.reset()
            return
        seeds = self._seeds if self._seeds is not None and len(self._seeds) == n else None
        self.runner = self.make_runner(n, deterministic=self._deterministic, seeds=seeds)

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.runner.act(obs)

    def see_privileged(self, privileged: list[dict], first: np.ndarray) -> None:
        """The true θ of each row for the next ``act`` (a teacher's runner; evaluator-only)."""
        self.runner.see_privileged(privileged, first)

    def memory(self) -> np.ndarray | None:
        state = self.runner.state
        if not state:
            return None
        return torch.cat([v.reshape(self.runner.n, -1) for v in state.values()], -1).numpy()


def load(value, env: EnvInfo, deterministic: bool = True, oracle_theta: bool = False):
    """(the agent, its :class:`~epistrap.policy.load.Policy`) of a ``checkpoint=`` value; the
    agent id is :func:`epistrap.paths.resolve_checkpoint`'s, the κ cache key the file's sha1;
    ``oracle_theta``: an RMA teacher, whose runner reads the true θ (its id and key marked)."""
    from epistrap.paths import file_sha1, resolve_checkpoint
    from epistrap.policy.load import ORACLE_SUFFIX, load_policy

    path, agent_id = resolve_checkpoint(value)
    policy = load_policy(path, env.obs_shape[0], env.gym_id, oracle_theta=oracle_theta)
    key, source = file_sha1(path), str(path)
    if policy.reads_true_theta:
        agent_id, key = agent_id + ORACLE_SUFFIX, key + ORACLE_SUFFIX
    agent = RunnerAgent.of_policy(policy, deterministic)
    return LoadedAgent(agent, agent_id, key, source), policy
