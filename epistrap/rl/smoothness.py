"""Temporal action smoothness (``agent.smooth_coeff``), CAPS's temporal term (Mysore et al. 2021,
"Regularizing Action Policies for Smooth Control with Reinforcement Learning").

Why it is here (#9): it was added on the hypothesis that a smooth policy loses little to an
action delay (a_{t-k} applied at step t). Measured, that is not what it bought: the shipped
``robust_single`` recipe without this term still loses nothing to a 1-step delay, but loses
27 % to one masked joint angle instead of nothing (README "Reference agents").

    L_T = λ_T · mean over consecutive steps (t, t+1) of one episode of ||μ(h_{t+1}) − μ(h_t)||² / d

with μ the policy's mean action in the env's units squashed to [−1, 1] (``tanh`` of TanhNormal's
``loc``), d the action dimension, pairs taken inside each training sequence (a pair whose second
step starts an episode is skipped). Off by default (λ_T = 0): the paper's PPO has no such term.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.modules import set_recurrent_mode


def mean_action(loc: torch.Tensor) -> torch.Tensor:
    """TanhNormal's squashed mean direction in [−1, 1] (the greedy action up to the env's
    affine map)."""
    return torch.tanh(loc)


def temporal_smoothness(loc: torch.Tensor, is_init: torch.Tensor) -> torch.Tensor:
    """Mean squared step-to-step change of ``tanh(loc)`` over one minibatch of sequences.

    ``loc [B, T, d]``, ``is_init [B, T(, 1)]``: True where a step starts an episode (the pair
    ending there crosses episodes and is left out)."""
    act = mean_action(loc)
    sq = (act[:, 1:] - act[:, :-1]).pow(2).mean(-1)  # [B, T-1]
    keep = ~is_init.reshape(loc.shape[:2]).bool()[:, 1:]
    return torch.where(keep, sq, torch.zeros_like(sq)).sum() / keep.sum().clamp_min(1)


def minibatch_loc(agent, minibatch: TensorDictBase, loss_out) -> torch.Tensor:
    """The actor's ``loc`` for every step of ``minibatch``: the fused loss's own (it keeps it when
    asked), else one pass of the TorchRL actor in recurrent mode."""
    if isinstance(loss_out, dict) and "loc" in loss_out:
        return loss_out["loc"]
    td = minibatch.select(*agent.actor.in_keys, strict=False).clone(False)
    with set_recurrent_mode(True):
        agent.actor(td)
    return td["loc"]
