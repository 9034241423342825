"""Networks of the off-policy learner (``agent=sac``, :mod:`epistrap.rl.sac`): a history
window as the memory, a tanh-Gaussian actor and an ensemble of Q critics over it.

Masks and delays make one observation an insufficient state; SAC's critic and actor read the
last ``sac.history`` agent inputs instead (observation, plus the previous action with
``agent.prev_action``), the frame-stack state of off-policy MuJoCo agents under partial
observability. Training reads whole windows from the replay buffer (the head networks below);
evaluation steps one observation at a time, so the evaluated actor is ``norm → WindowMemory →
head``, where :class:`WindowMemory` keeps the previous ``history − 1`` normalised inputs as its
recurrent state — declared as a TorchRL primer, so ``evaluate``, κ pre-training and calibration
carry it as they carry an LSTM's state, and a reset (``is_init``) empties it to zeros, as the
replay buffer's windows are zero before an episode's first step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch
from tensordict import TensorDictBase
from tensordict.nn import NormalParamExtractor, TensorDictModule, TensorDictModuleBase
from torch import nn
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal, ValueOperator

from epistrap.policy.normalizers import RunningObsNorm

STATE_KEY = "recurrent_state_window"


class WindowMemory(TensorDictModuleBase):
    """The last ``history`` normalised inputs, oldest first, flattened: ``[..., history · d]``.
    in_keys ``[observation_norm, state, is_init]``; out_keys ``[embed_actor, ("next", state)]``;
    the state is the previous ``history − 1`` inputs ``[..., 1, (history − 1) · d]``."""

    def __init__(self, in_dim: int, history: int):
        super().__init__()
        self.in_dim, self.history = int(in_dim), int(history)
        self.in_keys = ["observation_norm", STATE_KEY, "is_init"]
        self.out_keys = ["embed_actor", ("next", STATE_KEY)]

    def make_tensordict_primer(self):
        from torchrl.data import Unbounded
        from torchrl.envs import TensorDictPrimer

        width = max(1, (self.history - 1) * self.in_dim)
        return TensorDictPrimer({STATE_KEY: Unbounded(shape=(1, width))}, expand_specs=True)

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        x = td.get("observation_norm")
        state = td.get(STATE_KEY)[..., 0, :]
        if self.history == 1:
            td.set("embed_actor", x)
            td.set(("next", STATE_KEY), td.get(STATE_KEY))
            return td
        reset = td.get("is_init").reshape(*x.shape[:-1], 1).bool()
        state = torch.where(reset, torch.zeros_like(state), state)
        window = torch.cat([state, x], -1)
        td.set("embed_actor", window)
        td.set(("next", STATE_KEY), window[..., self.in_dim :].unsqueeze(-2))
        return td


def _relu_mlp(in_dim: int, out_dim: int, cells: list[int]) -> MLP:
    return MLP(in_features=in_dim, out_features=out_dim, num_cells=list(cells),
               activation_class=nn.ReLU)  # fmt: skip


class QNet(nn.Module):
    """Q(window, action) -> [..., 1]; SACLoss runs ``num_qvalue_nets`` copies of it batched."""

    def __init__(self, in_dim: int, act_dim: int, cells: list[int]):
        super().__init__()
        self.mlp = _relu_mlp(in_dim + act_dim, 1, cells)

    def forward(self, window: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.mlp(torch.cat([window, action], -1))


@dataclass
class SACAgent:
    """``actor``: what evaluation runs (norm → window → head); ``head``: the actor over a
    normalised window (``observation`` key), what SACLoss trains; ``qvalue``: one Q network,
    which SACLoss copies into its ensemble."""

    actor: ProbabilisticActor
    head: ProbabilisticActor
    qvalue: ValueOperator
    obs_norm: nn.Module
    window: WindowMemory
    recurrent: bool = True

    def primers(self, module: nn.Module | None = None):
        from torchrl.modules.utils import get_primers_from_module

        return get_primers_from_module(module if module is not None else self.actor, warn=False)


def sac_hidden(agent_cfg: Any) -> list[int]:
    return [int(c) for c in agent_cfg.sac.hidden]


def build_sac_agent(agent_cfg: Any, obs_dim: int, action_spec) -> SACAgent:
    """The actor, its head and the Q network for ``agent_cfg`` (``agent.sac.*``)."""
    act_dim = int(action_spec.shape[-1])
    history, cells = int(agent_cfg.sac.history), sac_hidden(agent_cfg)
    obs_norm = RunningObsNorm(obs_dim) if agent_cfg.normalize_obs else nn.Identity()
    width = history * obs_dim
    # SB3 / CleanRL's SAC actor: a state-dependent log-std, clamped (softplus keeps it > 0)
    loc_scale = nn.Sequential(
        _relu_mlp(width, 2 * act_dim, cells),
        NormalParamExtractor(scale_mapping="biased_softplus_1.0", scale_lb=1e-4),
    )
    dist_kwargs = {"low": action_spec.space.low, "high": action_spec.space.high, "tanh_loc": False}

    def actor_on(key: str, module_in) -> ProbabilisticActor:
        head = TensorDictModule(loc_scale, in_keys=[key], out_keys=["loc", "scale"])
        return ProbabilisticActor(
            module_in(head), in_keys=["loc", "scale"], spec=action_spec,
            distribution_class=TanhNormal, distribution_kwargs=dist_kwargs, return_log_prob=False,
        )  # fmt: skip

    from tensordict.nn import TensorDictSequential

    norm = TensorDictModule(obs_norm, in_keys=["observation"], out_keys=["observation_norm"])
    window = WindowMemory(obs_dim, history)
    actor = actor_on("embed_actor", lambda h: TensorDictSequential(norm, window, h))
    head = actor_on("observation", lambda h: h)
    qvalue = ValueOperator(QNet(width, act_dim, cells), in_keys=["observation", "action"])
    return SACAgent(actor, head, qvalue, obs_norm, window)
