"""The agent-facing pipeline: N stressed gymnasium envs in one vector env, wrapped for TorchRL.

``info["privileged"]`` is stripped before vectorisation (:class:`StripPrivileged`), so no
ground truth can reach the policy's tensordict; TorchRL's GymWrapper reads no info by default.
"""

from __future__ import annotations

from functools import partial
from typing import Any

import gymnasium as gym
import numpy as np
import torch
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

#: trainer-only scalars a :class:`~epistrap.envs.risk.RiskCost` adds (the safety-constrained agent)
TRAINER_INFO_KEYS = ("cost", "nominal")


class StripPrivileged(gym.Wrapper):
    """Drop ``info`` on the agent side: the evaluator-only channel (and the base env's
    ground-truth extras such as x_velocity) never enter the agent's tensordict. ``keep`` lets
    trainer-only scalars through (``cost``, ``nominal``): they land next to the reward as
    training signals and are never policy inputs (the policy reads ``observation`` only)."""

    def __init__(self, env: gym.Env, keep: tuple = ()):
        super().__init__(env)
        self.keep = tuple(keep)

    def _kept(self, info: dict) -> dict:
        return {k: info[k] for k in self.keep}

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return obs, self._kept(info)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, self._kept(info)


class PreviousAction(gym.Wrapper):
    """Agent side (``agent.prev_action=true``): the observation gets the action the policy sent
    at the previous step appended (zeros after a reset). Under an action delay the Markov state
    is (s_t, a_{t-1}, ..., a_{t-d}); a sampling policy cannot recover its own noisy past actions
    from observations alone, so RMA and RL²-style agents feed them back."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        o, a = env.observation_space, env.action_space
        self.observation_space = gym.spaces.Box(
            np.concatenate([o.low, a.low]).astype(np.float64),
            np.concatenate([o.high, a.high]).astype(np.float64),
            dtype=np.float64,
        )
        self._zeros = np.zeros(a.shape[0])

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return np.concatenate([obs, self._zeros]), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return (
            np.concatenate([obs, np.asarray(action, dtype=np.float64)]),
            reward,
            terminated,
            truncated,
            info,
        )


def _plain(cfg: Any) -> Any:
    return OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else cfg


def _plain_randomize(randomize):
    """(RandomizeConfig, sampler seed) as picklable plain values, or None."""
    return None if randomize is None else (_plain(randomize[0]), int(randomize[1]))


def _make_agent_env(
    env_cfg,
    stressor_cfg,
    condition,
    randomize=None,
    env_index: int = 0,
    prev_action: bool = False,
    risk: bool = False,
    teacher: str = "",
):
    """One agent-side env: a fixed stressor, or (``randomize`` = (config, sampler seed)) one
    redrawn per episode for env ``env_index``; ``prev_action`` appends the last action;
    ``risk`` adds the trainer-only ``cost`` / ``nominal`` info (:mod:`epistrap.envs.risk`);
    ``teacher`` (a belief name) appends the true θ's features in that belief's format
    (training-only, RMA phase 1: :mod:`epistrap.belief.teacher`)."""
    if randomize is None:
        env = make_env(env_cfg, stressor_cfg, condition)
    else:
        from epistrap.envs.make import make_base_env
        from epistrap.envs.randomize import RandomizedStressorEnv, StressorSampler

        rcfg, sampler_seed = randomize
        env = RandomizedStressorEnv(
            make_base_env(env_cfg), env_cfg, StressorSampler(rcfg, env_cfg, sampler_seed), env_index
        )
    if risk:
        from epistrap.envs.risk import RiskCost

        env = RiskCost(env, env_cfg["risk"])
    keep = TRAINER_INFO_KEYS if risk else ()
    if teacher:
        from epistrap.belief.teacher import TEACHER_KEY, AppendTeacherFeatures, TeacherTheta
        from epistrap.envs.perturbations import get

        env = TeacherTheta(env, teacher, get(env_cfg, "gym_id"))
        width, keep = env.width, (*keep, TEACHER_KEY)
    env = StripPrivileged(env, keep)
    env = PreviousAction(env) if prev_action else env
    return AppendTeacherFeatures(env, width) if teacher else env


def make_vector_env(
    env_cfg,
    stressor_cfg,
    num_envs: int,
    condition=None,
    vector: str = "sync",
    randomize=None,
    prev_action: bool = False,
    risk: bool = False,
    belief_input: str = "",
    belief_teacher: bool = False,
) -> gym.vector.VectorEnv:
    fns = [
        partial(
            _make_agent_env,
            _plain(env_cfg),
            _plain(stressor_cfg),
            condition,
            _plain_randomize(randomize),
            i,
            bool(prev_action),
            bool(risk),
            str(belief_input) if belief_teacher else "",
        )
        for i in range(int(num_envs))
    ]
    cls = gym.vector.AsyncVectorEnv if vector == "async" else gym.vector.SyncVectorEnv
    venv = cls(fns, autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    if belief_input and not belief_teacher:  # a batched belief step per vector step (conditioning)
        from epistrap.belief.conditioning import BeliefFeatures
        from epistrap.envs.perturbations import get

        obs_dim = venv.single_observation_space.shape[0] - (
            venv.single_action_space.shape[0] if prev_action else 0
        )
        venv = BeliefFeatures(venv, str(belief_input), obs_dim, get(env_cfg, "gym_id"))
    return venv


def vector_env_factory(
    env_cfg, stressor_cfg, agent_cfg, condition=None, randomize=None, risk: bool = False
):
    """A picklable constructor of the trainer's gymnasium vector env (what :func:`make_train_env`
    wraps for TorchRL; ``agent.collector=lean`` steps it directly)."""
    a = OmegaConf.create(agent_cfg) if isinstance(agent_cfg, dict) else agent_cfg
    randomize = _plain_randomize(randomize)
    return partial(
        make_vector_env,
        _plain(env_cfg),
        _plain(stressor_cfg),
        int(a.num_envs),
        condition,
        str(a.vector),
        randomize,
        bool(a.get("prev_action", False)),
        bool(risk),
        str(a.get("belief_input", "") or ""),
        bool(a.get("belief_teacher", False)),
    )


def make_train_env(
    env_cfg,
    stressor_cfg,
    agent_cfg,
    primers=None,
    seed: int = 0,
    condition=None,
    randomize=None,
    risk: bool = False,
) -> TransformedEnv:
    """GymWrapper(vector env) + InitTracker (memory resets), float32, step/return counters and
    the policy's recurrent-state ``primers`` (:meth:`~epistrap.policy.networks.Agent.primers`).
    Observation normalisation lives in the policy, so it reaches collector workers with the weights.
    ``randomize`` = (RandomizeConfig, sampler seed): every env draws its stressor per episode.
    ``risk``: add the trainer-only ``cost`` / ``nominal`` entries (:mod:`epistrap.envs.risk`)."""
    if isinstance(agent_cfg, dict):
        agent_cfg = OmegaConf.create(agent_cfg)
    venv = vector_env_factory(env_cfg, stressor_cfg, agent_cfg, condition, randomize, risk)()
    base = GymWrapper(venv, device="cpu")
    if risk:
        from torchrl.data import Unbounded
        from torchrl.envs import default_info_dict_reader

        n = int(agent_cfg.num_envs)
        base.set_info_dict_reader(
            default_info_dict_reader(
                list(TRAINER_INFO_KEYS),
                spec=[Unbounded((n,), dtype=torch.float32) for _ in TRAINER_INFO_KEYS],
            )
        )
    transforms = [InitTracker(), DoubleToFloat(), StepCounter(), RewardSum()]
    env = TransformedEnv(base, Compose(*transforms))
    if primers is not None:
        env.append_transform(primers.clone())
    env.set_seed(int(seed))
    return env


def env_factory(
    env_cfg,
    stressor_cfg,
    agent_cfg,
    primers=None,
    seed: int = 0,
    condition=None,
    randomize=None,
    risk: bool = False,
):
    """A picklable constructor for collector worker processes."""
    randomize = _plain_randomize(randomize)
    return partial(
        make_train_env,
        _plain(env_cfg),
        _plain(stressor_cfg),
        _plain(agent_cfg),
        primers,
        seed,
        condition,
        randomize,
        bool(risk),
    )
