"""Actor and critic as TorchRL modules (one builder for training, evaluation and κ pre-training).

Actor: observation -> RunningObsNorm -> memory -> MLP -> loc, state-independent scale -> TanhNormal.
Critic: the same normaliser -> its own memory -> MLP -> state_value.
A memory (``agent.memory``, registered in :data:`MEMORIES`) keeps its state in the tensordict;
the keys and shapes are whatever its ``make_tensordict_primer()`` declares, so no caller names
them: the env gets :meth:`Agent.primers`, the evaluator's
:class:`~epistrap.policy.runner.PolicyRunner` reads the actor's primers, and losses run under
``set_recurrent_mode(True)`` over sequences.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import torch
from tensordict.nn import (
    AddStateIndependentNormalScale,
    TensorDictModule,
    TensorDictSequential,
)
from torch import nn
from torchrl.modules import (
    MLP,
    GRUModule,
    LSTMModule,
    ProbabilisticActor,
    TanhNormal,
    ValueOperator,
)

from epistrap.policy.normalizers import RunningObsNorm
from epistrap.utils import EpistrapError


def _lstm(obs_dim: int, hidden: int, tag: str) -> LSTMModule:
    return LSTMModule(
        input_size=obs_dim,
        hidden_size=hidden,
        in_keys=["observation_norm", f"recurrent_state_h_{tag}", f"recurrent_state_c_{tag}"],
        out_keys=[
            f"embed_{tag}",
            ("next", f"recurrent_state_h_{tag}"),
            ("next", f"recurrent_state_c_{tag}"),
        ],
    )


def _gru(obs_dim: int, hidden: int, tag: str) -> GRUModule:
    return GRUModule(
        input_size=obs_dim,
        hidden_size=hidden,
        in_keys=["observation_norm", f"recurrent_state_{tag}"],
        out_keys=[f"embed_{tag}", ("next", f"recurrent_state_{tag}")],
    )


def _lru(obs_dim: int, hidden: int, tag: str):
    from epistrap.policy.lru import LRUModule

    return LRUModule(
        obs_dim,
        hidden,
        in_keys=["observation_norm", f"recurrent_state_lru_{tag}"],
        out_keys=[f"embed_{tag}", ("next", f"recurrent_state_lru_{tag}")],
    )


#: memory name -> builder(obs_dim, hidden, tag) returning a TorchRL recurrent module that reads
#: ``observation_norm`` (+ its state, ``is_init``) and writes ``embed_<tag>``
MEMORIES: dict[str, Callable[[int, int, str], nn.Module]] = {
    "lstm": _lstm,
    "gru": _gru,
    "lru": _lru,
}


def memory_of(agent_cfg: Any) -> str:
    """``agent.memory`` (``lstm`` when absent: checkpoints written before the field existed)."""
    return str(agent_cfg.get("memory") or "lstm")


def _mlp(in_dim: int, out_dim: int, cells: list[int], gain: float) -> MLP:
    mlp = MLP(
        in_features=in_dim, out_features=out_dim, num_cells=list(cells), activation_class=nn.Tanh
    )
    for layer in mlp.modules():
        if isinstance(layer, nn.Linear):  # CleanRL init: orthogonal, small last layer
            nn.init.orthogonal_(layer.weight, 2**0.5)
            nn.init.zeros_(layer.bias)
    last = [m for m in mlp.modules() if isinstance(m, nn.Linear)][-1]
    nn.init.orthogonal_(last.weight, gain)
    return mlp


@dataclass
class Agent:
    """``policy`` (actor then critic) is what the collector runs, so both memories' states are
    stored at every step; ``actor`` alone is what evaluation runs."""

    actor: ProbabilisticActor
    critic: TensorDictSequential
    policy: TensorDictSequential
    obs_norm: nn.Module  # RunningObsNorm shared by actor and critic (Identity when off)
    recurrent: bool
    # the pieces as plain modules, for the fused loss (agents/fused_loss.py) and fast rollouts
    actor_memory: nn.Module | None = None  # None: MLP agent
    critic_memory: nn.Module | None = None
    loc_net: nn.Module | None = None  # embed -> (loc, scale)
    value_net: nn.Module | None = None  # embed -> state value [..., 1]
    dist_kwargs: dict[str, Any] | None = None  # TanhNormal's low/high/tanh_loc

    def primers(self, module: nn.Module | None = None):
        """TensorDictPrimer of every recurrent state under ``module`` (default the policy), or
        None."""
        from torchrl.modules.utils import get_primers_from_module

        return get_primers_from_module(module if module is not None else self.policy, warn=False)


def feature_width(agent_cfg: Any) -> int:
    """The number of belief (or teacher) feature columns at the end of the policy's input."""
    from epistrap.policy.inputs import belief_of

    name = belief_of(agent_cfg)
    return _feature_width_of(name) if name else 0


@functools.lru_cache(maxsize=8)
def _feature_width_of(name: str) -> int:
    # loading a belief takes a while; the trainer asks twice (the normaliser, zero_features)
    from epistrap.belief.conditioning import load, n_features

    return int(n_features(load(name, obs_dim=None)))


def build_agent(agent_cfg: Any, obs_dim: int, action_spec) -> Agent:
    """Actor and critic for ``agent_cfg`` (recurrent with ``agent.memory`` or plain MLPs);
    ``agent.trainer=sac``: the off-policy learner's (:mod:`epistrap.policy.sac_nets`)."""
    if (agent_cfg.get("trainer") or "ppo") == "sac":
        from epistrap.policy.sac_nets import build_sac_agent

        return build_sac_agent(agent_cfg, obs_dim, action_spec)
    act_dim = action_spec.shape[-1]
    recurrent = bool(agent_cfg.recurrent)
    cells = list(agent_cfg.mlp_hidden)
    raw = 0 if agent_cfg.get("norm_features", True) else feature_width(agent_cfg)
    obs_norm = RunningObsNorm(obs_dim, raw_tail=raw) if agent_cfg.normalize_obs else nn.Identity()
    norm = TensorDictModule(obs_norm, in_keys=["observation"], out_keys=["observation_norm"])
    mem_a, mem_c, a_in, c_in, a_dim = _memories(agent_cfg, obs_dim, recurrent)
    # built in this order (actor memory, critic memory, actor head, critic head): the seed's
    # initial weights depend on it
    loc_scale = nn.Sequential(
        _mlp(a_dim, act_dim, cells, gain=0.01),
        AddStateIndependentNormalScale(
            act_dim, scale_lb=1e-4, init_value=float(agent_cfg.init_log_std)
        ),
    )
    loc_net = TensorDictModule(loc_scale, in_keys=[a_in], out_keys=["loc", "scale"])
    dist_kwargs = {"low": action_spec.space.low, "high": action_spec.space.high, "tanh_loc": False}
    actor = ProbabilisticActor(
        _chain(norm, mem_a, loc_net),
        in_keys=["loc", "scale"],
        spec=action_spec,
        distribution_class=TanhNormal,
        distribution_kwargs=dist_kwargs,
        return_log_prob=True,
    )
    value_mlp = _mlp(a_dim, 1, cells, gain=1.0)
    critic = _chain(norm, mem_c, ValueOperator(value_mlp, in_keys=[c_in]))
    return Agent(
        actor,
        critic,
        TensorDictSequential(actor, critic),
        obs_norm,
        recurrent,
        actor_memory=mem_a,
        critic_memory=mem_c,
        loc_net=loc_scale,
        value_net=value_mlp,
        dist_kwargs=dist_kwargs,
    )


def _memories(agent_cfg: Any, obs_dim: int, recurrent: bool):
    """(actor memory, critic memory, actor head's input key, critic head's input key, head
    width): the ``agent.memory`` modules, or none and the normalised observation (MLP agent)."""
    if not recurrent:
        return None, None, "observation_norm", "observation_norm", obs_dim
    name = memory_of(agent_cfg)
    if name not in MEMORIES:
        raise EpistrapError(f"agent.memory={name!r}: expected one of {', '.join(MEMORIES)}")
    h = int(agent_cfg.lstm_hidden)
    mem_a, mem_c = MEMORIES[name](obs_dim, h, "actor"), MEMORIES[name](obs_dim, h, "critic")
    return mem_a, mem_c, "embed_actor", "embed_critic", h


def _chain(norm: TensorDictModule, memory: nn.Module | None, head) -> TensorDictSequential:
    """normaliser -> memory (when recurrent) -> head."""
    if memory is None:
        return TensorDictSequential(norm, head)
    return TensorDictSequential(norm, memory, head)


def set_torch_threads(n: int) -> None:
    if n and n > 0:
        torch.set_num_threads(int(n))
