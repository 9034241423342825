"""TorchRL's PPO pieces computed straight on the agent's torch modules (#8): ``FusedPPOLoss``
(ClipPPOLoss's numbers) and ``FusedPolicy`` (the collection policy's outputs).

Same numbers as ``ClipPPOLoss(actor, critic, normalize_advantage=True, loss_critic_type="l2")``
in recurrent mode (``tests/test_fused_loss.py`` compares values and gradients on real batches
with episode starts inside the training sequences), at about a third of the cost per minibatch
on CPU: the ClipPPOLoss path spends most of its time on tensordict plumbing and on the
recurrent modules' generic split-and-pad of every minibatch, not on arithmetic.

What it computes, per minibatch of sequences ``[B, T]`` (or frames ``[N]`` for the MLP agent):

- memories: a sequence is cut at every ``is_init`` inside it; each piece starts from the state
  stored at its first step (what TorchRL's split-and-pad does). The pieces are laid out as rows,
  left-aligned, and run through ``nn.LSTM``/``nn.GRU`` in one call; the tail of a row past its
  piece is filler the causal recurrence never lets back into the valid outputs. Other memories
  (the LRU) run their own module under ``set_recurrent_mode(True)``.
- ratio ``r = exp(log π(a|h) − log π_old(a|h))``; ``A`` standardised over the minibatch's valid
  steps (``shifted_valid`` from the shifted GAE); ``loss_objective = −mean min(r A, clip(r) A)``;
  ``loss_critic = critic_coeff · mean (V − V_target)²``; entropy (when ``entropy_coeff > 0``) by
  one reparameterised sample, as TorchRL estimates it for TanhNormal.
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import nn
from torchrl.modules import GRUModule, LSTMModule, TanhNormal, set_recurrent_mode
from torchrl.modules.distributions.utils import sample_and_log_prob

from epistrap.policy.networks import Agent


def segments(is_init: torch.Tensor):
    """Cut every row of ``is_init [B, T]`` at its episode starts.

    Returns (row_item [R], row_start [R], row_of [B, T], pos [B, T]): the item and first step of
    each of the R pieces (item-major), and for every (item, step) its piece and position in it."""
    B, T = is_init.shape
    start = is_init.clone()
    start[:, 0] = True
    row_item, row_start = start.nonzero(as_tuple=True)
    per_item = start.sum(1)
    first_row = per_item.cumsum(0) - per_item
    row_of = first_row[:, None] + start.long().cumsum(1) - 1
    pos = torch.arange(T)[None, :] - row_start[row_of]
    return row_item, row_start, row_of, pos


def _rnn_over_pieces(
    rnn: nn.RNNBase, x: torch.Tensor, states, is_init: torch.Tensor
) -> torch.Tensor:
    """``rnn`` (batch_first) over ``x [B, T, D]`` restarted at each ``is_init`` from the stored
    ``states`` (each ``[B, T, layers, H]``); returns the outputs ``[B, T, H]``."""
    B, T = is_init.shape
    if not bool(is_init[:, 1:].any()):  # the common case: one piece per row
        h0 = tuple(s[:, 0].transpose(0, 1).contiguous() for s in states)
        y, _ = rnn(x, h0 if len(h0) > 1 else h0[0])
        return y
    row_item, row_start, row_of, pos = segments(is_init)
    t_idx = (row_start[:, None] + torch.arange(T)[None, :]).clamp(max=T - 1)
    xr = x[row_item[:, None], t_idx]
    h0 = tuple(s[row_item, row_start].transpose(0, 1).contiguous() for s in states)
    y, _ = rnn(xr, h0 if len(h0) > 1 else h0[0])
    return y[row_of, pos]


def memory_sequence(memory: nn.Module, x: torch.Tensor, mb: TensorDictBase) -> torch.Tensor:
    """The memory's output for every step of the minibatch ``mb [B, T]`` given its input ``x``."""
    is_init = mb["is_init"].squeeze(-1).bool()
    if isinstance(memory, LSTMModule):
        return _rnn_over_pieces(
            memory.lstm, x, (mb[memory.in_keys[1]], mb[memory.in_keys[2]]), is_init
        )
    if isinstance(memory, GRUModule):
        return _rnn_over_pieces(memory.gru, x, (mb[memory.in_keys[1]],), is_init)
    keys = [k for k in memory.in_keys[1:] if k != "is_init"]
    td = TensorDict(
        {memory.in_keys[0]: x, "is_init": mb["is_init"], **{k: mb[k] for k in keys}},
        batch_size=mb.shape,
    )
    with set_recurrent_mode(True):
        memory(td)
    return td[memory.out_keys[0]]


def _masked_mean(x: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
    if mask is None:
        return x.mean()
    return torch.where(mask, x, torch.zeros_like(x)).sum() / mask.sum().clamp_min(1)


def _mask_like(mask: torch.Tensor | None, x: torch.Tensor) -> torch.Tensor | None:
    if mask is None:
        return None
    while mask.ndim > x.ndim and mask.shape[-1] == 1:
        mask = mask.squeeze(-1)
    return mask.reshape(mask.shape + (1,) * (x.ndim - mask.ndim)).expand_as(x)


#: truncation of the decoupled objective's staleness weight π_prox / π_behaviour (V-trace's ρ̄
#: idea: a stale sample's weight may not grow without bound)
BEHAVIOUR_WEIGHT_MAX = 2.0


class FusedPPOLoss(nn.Module):
    """``forward(minibatch) -> {loss_objective, loss_critic[, loss_entropy, entropy], kl_approx,
    clip_fraction, explained_variance}``, the keys and reductions of ClipPPOLoss."""

    def __init__(
        self,
        agent: Agent,
        clip_epsilon: float,
        critic_coeff: float,
        entropy_coeff: float = 0.0,
        normalize_advantage: bool = True,
    ):
        super().__init__()
        self.agent, self.normalize_advantage = agent, bool(normalize_advantage)
        self.clip_low, self.clip_high = math.log1p(-clip_epsilon), math.log1p(clip_epsilon)
        self.critic_coeff, self.entropy_coeff = float(critic_coeff), float(entropy_coeff)
        self.keep_loc = (
            False  # True: the output also holds the actor's ``loc`` (agent.smooth_coeff)
        )

    def embeds(self, mb: TensorDictBase):
        a = self.agent
        x = a.obs_norm(mb["observation"])
        if not a.recurrent:
            return x, x
        return memory_sequence(a.actor_memory, x, mb), memory_sequence(a.critic_memory, x, mb)

    @torch.no_grad()
    def log_prob(self, items: TensorDictBase) -> torch.Tensor:
        """log π(action) of the current actor on ``items [B, T]`` (sequences as the minibatches
        cut them, memories from their stored start states): the decoupled objective's π_prox."""
        a = self.agent
        x = a.obs_norm(items["observation"])
        embed = memory_sequence(a.actor_memory, x, items) if a.recurrent else x
        return TanhNormal(*a.loc_net(embed), **a.dist_kwargs).log_prob(items["action"])

    def forward(self, mb: TensorDictBase) -> dict[str, torch.Tensor]:
        """ClipPPOLoss's objective; with ``prox_log_prob`` in ``mb`` the decoupled one
        (Hilton et al. 2021, "Batch size-invariance for policy optimization", Eq. 3): the ratio
        is clipped against π_prox (the policy at the update's start) and weighted by
        π_prox / π_behaviour (truncated at ``BEHAVIOUR_WEIGHT_MAX``), so data an async collector
        gathered with older weights is not clipped away from the first step."""
        a = self.agent
        embed_actor, embed_critic = self.embeds(mb)
        loc, scale = a.loc_net(embed_actor)
        dist = TanhNormal(loc, scale, **a.dist_kwargs)
        log_prob = dist.log_prob(mb["action"])
        prev = mb["action_log_prob"]
        advantage = mb["advantage"]
        valid = mb.get("shifted_valid", None)
        mask = _mask_like(valid, advantage)
        count = advantage.numel() if mask is None else mask.sum().clamp_min(1)
        m = torch.ones_like(advantage) if mask is None else mask.to(advantage.dtype)
        if (
            self.normalize_advantage
        ):  # off for MaxInfo-PPO: its (A_R - λ A_C)/(1 + λ) is standardised per part
            loc_adv = (advantage * m).sum() / count
            scale_adv = (((advantage - loc_adv).pow(2) * m).sum() / count).sqrt().clamp_min(1e-4)
            advantage = (advantage - loc_adv) / scale_adv

        prox = mb.get("prox_log_prob", None)
        log_weight = (log_prob - (prev if prox is None else prox)).unsqueeze(-1)
        clipped = log_weight.clamp(self.clip_low, self.clip_high)
        gain = torch.minimum(log_weight.exp() * advantage, clipped.exp() * advantage)
        if prox is not None:  # decoupled: the clip is about the update's start, staleness weighted
            gain = gain * (prox - prev).exp().clamp(max=BEHAVIOUR_WEIGHT_MAX).unsqueeze(-1)
        out = {
            "loss_objective": _masked_mean(-gain, mask),
            "clip_fraction": (clipped != log_weight).to(log_weight.dtype).mean(),
            "kl_approx": (prev - log_prob).detach().mean(),
        }
        if self.keep_loc:
            out["loc"] = loc
        if self.entropy_coeff > 0:
            entropy = -dist.log_prob(dist.rsample())
            out["entropy"] = entropy.detach().mean()
            out["loss_entropy"] = _masked_mean(
                -self.entropy_coeff * entropy, _mask_like(valid, entropy)
            )
        value = a.value_net(embed_critic)
        target = mb["value_target"]
        sq = (value - target).pow(2)
        out["loss_critic"] = _masked_mean(
            self.critic_coeff * sq, mask
        )  # sq, gain: advantage's shape
        with torch.no_grad():
            resid = torch.var(target - value, correction=0, dim=0)
            total = torch.var(target, correction=0, dim=0)
            out["explained_variance"] = (
                1.0 - resid / (total + torch.finfo(target.dtype).eps)
            ).mean()
        return out


def state_keys(memory: nn.Module) -> list:
    """The recurrent-state keys an LSTM (h, c) or GRU (h) memory reads and writes."""
    return list(memory.in_keys[1:3] if isinstance(memory, LSTMModule) else memory.in_keys[1:2])


def rnn_step(memory: nn.Module, x: torch.Tensor, states, is_init: torch.Tensor):
    """One step of an LSTM / GRU memory for N envs on plain tensors: ``states`` (each
    ``[N, layers, H]``, :func:`state_keys` order) are zeroed where ``is_init [N]`` (as TorchRL's
    sequential mode does); returns the output ``[N, H]`` and the new states."""
    init = is_init.reshape(-1, 1, 1)
    s = [torch.where(init, 0.0, v).transpose(0, 1).contiguous() for v in states]
    rnn = memory.lstm if isinstance(memory, LSTMModule) else memory.gru
    y, new = rnn(x.unsqueeze(1), tuple(s) if len(s) > 1 else s[0])
    new = new if isinstance(new, tuple) else (new,)
    return y.squeeze(1), tuple(v.transpose(0, 1) for v in new)


def _memory_step(memory: nn.Module, x: torch.Tensor, td: TensorDictBase) -> torch.Tensor:
    """One step of the memory for every env of ``td [N]``: reads its state, writes
    ``("next", state)``, returns the output."""
    if isinstance(memory, (LSTMModule, GRUModule)):
        keys = state_keys(memory)
        y, new = rnn_step(memory, x, [td[k] for k in keys], td["is_init"])
        for k, v in zip(keys, new, strict=True):
            td.set(("next", k), v)
        return y
    memory(td.set(memory.in_keys[0], x))
    return td[memory.out_keys[0]]


def sample_step(agent: Agent, embed_actor: torch.Tensor, embed_critic: torch.Tensor):
    """The heads of one collection step: (action, log_prob, state_value); one reparameterised
    TanhNormal draw, as ProbabilisticActor samples."""
    loc, scale = agent.loc_net(embed_actor)
    action, log_prob = sample_and_log_prob(
        TanhNormal(loc, scale, **agent.dist_kwargs), reparameterize=True
    )
    return action, log_prob, agent.value_net(embed_critic)


class FusedPolicy(TensorDictModuleBase):
    """The collector's policy (actor then critic, one step per env) on plain torch: writes
    ``action``, ``action_log_prob`` (one reparameterised TanhNormal draw, as ProbabilisticActor
    samples), ``state_value`` and the memories' ``("next", state)``. For collection only: it
    always samples (evaluation runs the actor through :mod:`epistrap.policy.runner`)."""

    def __init__(self, agent: Agent):
        super().__init__()
        self.agent = agent
        mem = [m for m in (agent.actor_memory, agent.critic_memory) if m is not None]
        states = [k for m in mem for k in m.in_keys[1:] if k != "is_init"]
        self.in_keys = ["observation", *(["is_init"] if mem else []), *states]
        self.out_keys = ["action", "action_log_prob", "state_value", *(("next", k) for k in states)]

    @torch.no_grad()
    def forward(self, td: TensorDictBase) -> TensorDictBase:
        a = self.agent
        shape = td.shape
        flat = td.reshape(-1) if td.ndim != 1 else td
        x = a.obs_norm(flat["observation"])
        ea = _memory_step(a.actor_memory, x, flat) if a.recurrent else x
        ec = _memory_step(a.critic_memory, x, flat) if a.recurrent else x
        action, log_prob, value = sample_step(a, ea, ec)
        flat.set("action", action)
        flat.set("action_log_prob", log_prob)
        flat.set("state_value", value)
        if flat is not td:
            td.update(flat.reshape(shape))
        return td
