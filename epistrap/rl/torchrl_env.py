"""The agent-facing pipeline: N stressed gymnasium envs in one vector env, wrapped for TorchRL.

``info["privileged"]`` is stripped before vectorisation (:class:`StripPrivileged`), so no
ground truth can reach the policy's tensordict; TorchRL's GymWrapper reads no info by default.
"""

from __future__ import annotations

from functools import partial
from typing import Any

import gymnasium as gym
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
from epistrap.envs.teaching import GearShifted, SensingShifted
from epistrap.policy.inputs import (
    INPUTS,
    InputContext,
    InputsWrapper,
    PolicyInputs,
    PrivilegedRow,
    belief_of,
    input_names,
)

#: trainer-only scalars a :class:`~epistrap.envs.risk.RiskCost` adds (the safety-constrained agent)
TRAINER_INFO_KEYS = ("cost", "nominal")
#: the trainer-only scalars :mod:`epistrap.envs.teaching` adds (ppo_distil)
GEAR_SHIFTED_KEY, SENSING_SHIFTED_KEY = GearShifted.KEY, SensingShifted.KEY


class StripPrivileged(gym.Wrapper):
    """Drop ``info`` on the agent side: the evaluator-only channel (and the base env's
    ground-truth extras such as x_velocity) never enter the agent's tensordict. ``keep`` lets
    trainer-only scalars through (``cost``, ``nominal``): they land next to the reward as
    training signals and are never policy inputs (the policy reads ``observation`` only).
    ``privileged_inputs``: the policy has a block that reads the true θ (an RMA teacher): the
    privileged dict travels on, unopened, to :class:`~epistrap.policy.inputs.InputsWrapper`,
    which turns it into that block's columns and removes it."""

    def __init__(self, env: gym.Env, keep: tuple = (), privileged_inputs: bool = False):
        super().__init__(env)
        self.keep, self.privileged_inputs = tuple(keep), bool(privileged_inputs)

    def _kept(self, info: dict) -> dict:
        kept = {k: info[k] for k in self.keep}
        if self.privileged_inputs:
            kept[PrivilegedRow.KEY] = PrivilegedRow(info.get("privileged"))
        return kept

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return obs, self._kept(info)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, self._kept(info)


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
    risk: bool = False,
    privileged_inputs: bool = False,
    gear_below: float = 0.0,
):
    """One agent-side env: a fixed stressor, or (``randomize`` = (config, sampler seed)) one
    redrawn per episode for env ``env_index``; ``risk`` adds the trainer-only ``cost`` /
    ``nominal`` info (:mod:`epistrap.envs.risk`); ``privileged_inputs``: hand the privileged
    dict on to a policy block that reads it (training-only, RMA phase 1); ``gear_below`` > 0 adds
    the trainer-only ``gear_shifted`` and ``sensing_shifted`` info
    (:mod:`epistrap.envs.teaching`)."""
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
    if gear_below > 0:  # the distilling trainer's signals (both cheap: read, never change)
        env = SensingShifted(GearShifted(env, gear_below))
        keep = (*keep, GEAR_SHIFTED_KEY, SENSING_SHIFTED_KEY)
    return StripPrivileged(env, keep, privileged_inputs)


def make_vector_env(
    env_cfg,
    stressor_cfg,
    num_envs: int,
    condition=None,
    vector: str = "sync",
    randomize=None,
    risk: bool = False,
    inputs: tuple[str, ...] = (),
    belief: str = "",
    gear_below: float = 0.0,
) -> gym.vector.VectorEnv:
    """The agent-side vector env; ``inputs`` (:func:`epistrap.policy.inputs.input_names`) and
    ``belief``: the blocks the policy reads after the observation (:class:`InputsWrapper`);
    ``gear_below``: :func:`_make_agent_env`'s."""
    privileged = any(INPUTS[x].privileged for x in inputs)
    fns = [
        partial(
            _make_agent_env,
            _plain(env_cfg),
            _plain(stressor_cfg),
            condition,
            _plain_randomize(randomize),
            i,
            bool(risk),
            privileged,
            float(gear_below),
        )
        for i in range(int(num_envs))
    ]
    cls = gym.vector.AsyncVectorEnv if vector == "async" else gym.vector.SyncVectorEnv
    venv = cls(fns, autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    if not inputs:
        return venv
    from epistrap.utils.config import get

    act = venv.single_action_space
    ctx = InputContext(
        obs_dim=int(venv.single_observation_space.shape[0]), act_low=act.low, act_high=act.high,
        belief=str(belief), env_id=get(env_cfg, "gym_id"),
    )  # fmt: skip
    return InputsWrapper(venv, PolicyInputs(list(inputs), ctx, int(num_envs)))


def vector_env_factory(
    env_cfg, stressor_cfg, agent_cfg, condition=None, randomize=None, risk: bool = False,
    gear_below: float = 0.0,
):  # fmt: skip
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
        bool(risk),
        tuple(input_names(a)),
        belief_of(a),
        float(gear_below),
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
