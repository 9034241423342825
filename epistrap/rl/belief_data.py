"""Training data for the belief (paper Sec. 5.3: the prior p(θ) of randomised training): N envs
in lockstep, each episode's stressor drawn by :class:`~epistrap.envs.randomize.StressorSampler`
from the prior (so θ comes from the privileged channel of the real wrappers), each episode's
behaviour drawn from a policy mixture — the shipped agents (``load_policy`` and its runner,
greedy) with Gaussian action noise of a few levels, and uniformly random actions — so the
belief is not tied to one gait. Every draw is a function of (seed, env index, episode index),
and the policies are deterministic given their inputs: the same seed gives the same data.

The data is one dict of arrays in the format of :mod:`epistrap.belief.data`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from epistrap.belief.data import RANDOM, Episode, pack
from epistrap.belief.spec import BeliefSpec

__all__ = ["collect", "draw_behaviour", "PolicyMixture"]


class PolicyMixture:
    """Greedy actions of every named shipped agent for all N envs at once (their memories see
    every env's observations; only the drawn one's action is sent)."""

    def __init__(self, names, n: int, obs_dim: int, env_name: str):
        from epistrap.paths import resolve_checkpoint
        from epistrap.policy.load import load_policy

        self.runners = {}
        for name in names:
            if name != RANDOM:
                policy = load_policy(resolve_checkpoint(name)[0], obs_dim, env_name)
                self.runners[name] = policy.runner(n)

    def act(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        return {name: r.act(obs) for name, r in self.runners.items()}

    def sent(self, i: int, action: np.ndarray) -> None:
        """The action env i really sent (noise included) is each agent's previous action."""
        for r in self.runners.values():
            r.sent([i], action)

    def reset(self, i: int) -> None:
        for r in self.runners.values():
            r.reset(np.array([i]))


def draw_behaviour(seed: int, env_index: int, episode: int, policies, noise_levels):
    """(policy name, action-noise std, noise generator) of one episode."""
    rng = np.random.default_rng([int(seed), int(env_index), int(episode), 0xBE11])
    w = np.array([float(p["weight"]) for p in policies])
    name = str(policies[int(rng.choice(len(policies), p=w / w.sum()))]["name"])
    noise = float(noise_levels[int(rng.integers(len(noise_levels)))]) if noise_levels else 0.0
    return name, (0.0 if name == RANDOM else noise), rng


def _meta(env, i: int, policy: str, noise: float) -> dict[str, Any]:
    from epistrap.envs.make import describe_half

    cur = env.current
    return {
        "env": i,
        "episode": env.episode,
        "policy": policy,
        "noise": noise,
        "onset": int(cur["onset"]),
        "observation": describe_half(cur["observation"], env.env_cfg),
        "dynamics": describe_half(cur["dynamics"], env.env_cfg),
    }


class _Collector:
    """The lockstep loop of :func:`collect` (one object so each piece stays small)."""

    def __init__(self, bcfg, prior, env_cfg, spec: BeliefSpec, seed: int):
        from epistrap.envs.make import make_base_env
        from epistrap.envs.randomize import RandomizedStressorEnv, StressorSampler

        self.bcfg, self.spec, self.seed = bcfg, spec, int(seed)
        self.n = int(bcfg.envs)
        self.policies = [dict(name=str(p.name), weight=float(p.weight)) for p in bcfg.policies]
        self.noise = [float(x) for x in bcfg.action_noise]
        sampler = StressorSampler(prior, env_cfg, self.seed)
        self.envs = [
            RandomizedStressorEnv(make_base_env(env_cfg), env_cfg, sampler, i)
            for i in range(self.n)
        ]
        self.space = self.envs[0].action_space
        # the gym id, as the evaluator passes it: a belief-reading agent checks its belief's env
        self.mix = PolicyMixture(
            [p["name"] for p in self.policies], self.n, spec.obs_dim, str(env_cfg.gym_id)
        )
        self.done: list[dict] = []
        self.metas: list[dict] = []
        self.rows = 0

    def start(self, i: int, seed: int | None = None) -> np.ndarray:
        obs, info = self.envs[i].reset(seed=seed)
        ep = self.envs[i].episode
        policy, noise, rng = draw_behaviour(self.seed, i, ep, self.policies, self.noise)
        self.cur[i] = Episode(_meta(self.envs[i], i, policy, noise))
        self.rng[i] = rng
        self.cur[i].add(obs, info["privileged"], self.spec, first=True)
        self.mix.reset(i)
        return obs

    def action(self, i: int, greedy: dict[str, np.ndarray]) -> np.ndarray:
        meta, rng = self.cur[i].meta, self.rng[i]
        lo, hi = self.space.low, self.space.high
        if meta["policy"] == RANDOM:
            return rng.uniform(lo, hi).astype(np.float32)
        a = greedy[meta["policy"]][i] + meta["noise"] * rng.standard_normal(lo.shape)
        return np.clip(a, lo, hi).astype(np.float32)

    def finish(self, i: int) -> None:
        ep = self.cur[i]
        self.done.append(ep.arrays(self.spec.act_dim))
        self.metas.append(ep.meta)
        self.rows += len(ep.rows["obs"])

    def run(self, steps: int, bar) -> dict[str, np.ndarray]:
        self.cur: list[Episode | None] = [None] * self.n
        self.rng: list = [None] * self.n
        obs = np.stack([self.start(i, seed=self.seed * 1000 + i) for i in range(self.n)])
        active = np.ones(self.n, dtype=bool)
        while active.any():
            greedy = self.mix.act(obs)
            for i in np.flatnonzero(active):
                a = self.action(i, greedy)
                self.cur[i].rows["act"].append(a)
                self.mix.sent(i, a)
                o, _, term, trunc, info = self.envs[i].step(a)
                self.cur[i].add(o, info["privileged"], self.spec, first=False)
                obs[i] = o
                bar.update(1)
                if term or trunc:
                    self.finish(i)
                    if self.rows + sum(len(c.rows["obs"]) for c in self.cur if c) < steps:
                        obs[i] = self.start(i)
                    else:
                        active[i], self.cur[i] = False, None
        return pack(self.done, self.metas)


def collect(bcfg, prior, env_cfg, spec: BeliefSpec, seed: int, progress: bool = False):
    """About ``bcfg.data_steps`` rows (whole episodes; the run stops starting new ones once the
    rows collected and under way reach it) from the prior and the policy mixture."""
    from epistrap.utils.progress import progress_bar

    steps = int(bcfg.data_steps)
    with progress_bar(total=steps, desc="belief data", unit="step", disable=not progress) as bar:
        return _Collector(bcfg, prior, env_cfg, spec, seed).run(steps, bar)
