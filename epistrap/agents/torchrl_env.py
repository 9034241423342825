"""The agent-facing pipeline: N stressed gymnasium envs in one vector env, wrapped for TorchRL.

``info["privileged"]`` is stripped before vectorisation (:class:`StripPrivileged`), so no
ground truth can reach the policy's tensordict; TorchRL's GymWrapper reads no info by default.
"""

from __future__ import annotations

from functools import partial
from typing import Any

import gymnasium as gym
from omegaconf import DictConfig, OmegaConf
from torchrl.envs import (
    Compose,
    DoubleToFloat,
    GymWrapper,
    InitTracker,
    RewardSum,
    StepCounter,
    TransformedEnv,
)

from epistrap.envs import make_env


class StripPrivileged(gym.Wrapper):
    """Drop ``info`` entirely on the agent side: the evaluator-only channel (and the base env's
    ground-truth extras such as x_velocity) never enter the agent's tensordict."""

    def reset(self, **kwargs):
        obs, _ = self.env.reset(**kwargs)
        return obs, {}

    def step(self, action):
        obs, reward, terminated, truncated, _ = self.env.step(action)
        return obs, reward, terminated, truncated, {}


def _plain(cfg: Any) -> Any:
    return OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else cfg


def _make_agent_env(env_cfg, stressor_cfg, condition, randomize=None, env_index: int = 0):
    """One agent-side env: a fixed stressor, or (``randomize`` = (config, sampler seed)) one
    redrawn per episode for env ``env_index``."""
    if randomize is None:
        return StripPrivileged(make_env(env_cfg, stressor_cfg, condition))
    from epistrap.envs.make import make_base_env
    from epistrap.envs.randomize import RandomizedStressorEnv, StressorSampler

    rcfg, sampler_seed = randomize
    return StripPrivileged(RandomizedStressorEnv(make_base_env(env_cfg), env_cfg,
                                                 StressorSampler(rcfg, env_cfg, sampler_seed), env_index))


def make_vector_env(env_cfg, stressor_cfg, num_envs: int, condition=None, vector: str = "sync",
                    randomize=None) -> gym.vector.VectorEnv:
    fns = [partial(_make_agent_env, _plain(env_cfg), _plain(stressor_cfg), condition,
                   None if randomize is None else (_plain(randomize[0]), int(randomize[1])), i)
           for i in range(int(num_envs))]
    cls = gym.vector.AsyncVectorEnv if vector == "async" else gym.vector.SyncVectorEnv
    return cls(fns, autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)


def make_train_env(env_cfg, stressor_cfg, agent_cfg, primers=None, seed: int = 0, condition=None,
                   randomize=None) -> TransformedEnv:
    """GymWrapper(vector env) + InitTracker (memory resets), float32, step/return counters and
    the policy's recurrent-state ``primers`` (:meth:`~epistrap.agents.networks.Agent.primers`).
    Observation normalisation lives in the policy, so it reaches collector workers with the weights.
    ``randomize`` = (RandomizeConfig, sampler seed): every env draws its stressor per episode."""
    if isinstance(agent_cfg, dict):
        agent_cfg = OmegaConf.create(agent_cfg)
    venv = make_vector_env(env_cfg, stressor_cfg, agent_cfg.num_envs, condition, agent_cfg.vector, randomize)
    base = GymWrapper(venv, device="cpu")
    transforms = [InitTracker(), DoubleToFloat(), StepCounter(), RewardSum()]
    env = TransformedEnv(base, Compose(*transforms))
    if primers is not None:
        env.append_transform(primers.clone())
    env.set_seed(int(seed))
    return env


def env_factory(env_cfg, stressor_cfg, agent_cfg, primers=None, seed: int = 0, condition=None, randomize=None):
    """A picklable constructor for collector worker processes."""
    if randomize is not None:
        randomize = (_plain(randomize[0]), int(randomize[1]))
    return partial(make_train_env, _plain(env_cfg), _plain(stressor_cfg), _plain(agent_cfg), primers, seed,
                   condition, randomize)
