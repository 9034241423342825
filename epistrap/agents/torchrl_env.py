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


def _make_agent_env(env_cfg, stressor_cfg, condition):
    return StripPrivileged(make_env(env_cfg, stressor_cfg, condition))


def make_vector_env(env_cfg, stressor_cfg, num_envs: int, condition=None, vector: str = "sync") -> gym.vector.VectorEnv:
    fn = partial(_make_agent_env, _plain(env_cfg), _plain(stressor_cfg), condition)
    cls = gym.vector.AsyncVectorEnv if vector == "async" else gym.vector.SyncVectorEnv
    return cls([fn] * int(num_envs), autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)


def make_train_env(env_cfg, stressor_cfg, agent_cfg, primers=None, seed: int = 0, condition=None) -> TransformedEnv:
    """GymWrapper(vector env) + InitTracker (memory resets), float32, step/return counters and
    the policy's recurrent-state ``primers`` (:meth:`~epistrap.agents.networks.Agent.primers`).
    Observation normalisation lives in the policy, so it reaches collector workers with the weights."""
    if isinstance(agent_cfg, dict):
        agent_cfg = OmegaConf.create(agent_cfg)
    venv = make_vector_env(env_cfg, stressor_cfg, agent_cfg.num_envs, condition, agent_cfg.vector)
    base = GymWrapper(venv, device="cpu")
    transforms = [InitTracker(), DoubleToFloat(), StepCounter(), RewardSum()]
    env = TransformedEnv(base, Compose(*transforms))
    if primers is not None:
        env.append_transform(primers.clone())
    env.set_seed(int(seed))
    return env


def env_factory(env_cfg, stressor_cfg, agent_cfg, primers=None, seed: int = 0, condition=None):
    """A picklable constructor for collector worker processes."""
    return partial(make_train_env, _plain(env_cfg), _plain(stressor_cfg), _plain(agent_cfg), primers, seed, condition)
