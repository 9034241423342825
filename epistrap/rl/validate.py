"""The checks an ``agent`` config passes before :class:`~epistrap.rl.trainer.PPOTrainer`
builds anything (each bad value a one-line :class:`~epistrap.utils.EpistrapError` naming it),
and the seeding every run starts from."""

from __future__ import annotations

import random

import numpy as np
import torch
from omegaconf import DictConfig

from epistrap.policy.inputs import validate_inputs
from epistrap.utils import EpistrapError


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


#: TorchRL's Collector in this process (sync) or a worker (async); the lean collector
#: (agents/lean_collector.py) in a worker (lean) or in this process (lean_sync)
COLLECTORS = ("sync", "async", "lean", "lean_sync")
#: the memories whose step the lean collector runs on plain tensors (the LRU steps through its
#: TorchRL module)
LEAN_MEMORIES = ("lstm", "gru")


def _validate_lean(a) -> None:
    """The lean collectors run the fused policy on LSTM, GRU or MLP agents only."""
    if a.collector not in ("lean", "lean_sync"):
        return
    memory = str(a.get("memory", "lstm"))
    lru = a.recurrent and memory not in LEAN_MEMORIES
    why = (
        f"agent.memory={memory} steps through TorchRL" if lru
        else "agent.impl=torchrl runs TorchRL's policy" if a.get("impl", "fused") == "torchrl"
        else ""
    )  # fmt: skip
    if why:
        raise EpistrapError(f"agent.collector={a.collector}: {why}; use sync or async")


def validate_agent(a: DictConfig, seed: int = 0) -> None:
    if seed < 0:
        raise EpistrapError(f"seed={seed}: must be >= 0")
    for key in ("total_frames", "num_envs", "rollout_len", "epochs", "num_minibatches", "seq_len"):
        if int(a[key]) < 1:
            raise EpistrapError(f"agent.{key}={a[key]}: must be >= 1")
    if a.recurrent and a.rollout_len % a.seq_len:
        raise EpistrapError(
            f"agent.seq_len={a.seq_len}: must divide agent.rollout_len={a.rollout_len}"
        )
    n_items = a.num_envs * (a.rollout_len // a.seq_len if a.recurrent else a.rollout_len)
    if a.num_minibatches > n_items:
        raise EpistrapError(
            f"agent.num_minibatches={a.num_minibatches}: more than the {n_items} items per batch"
        )
    if a.get("impl", "fused") not in ("fused", "torchrl"):
        raise EpistrapError(f"agent.impl={a.impl!r}: expected fused or torchrl")
    _validate_lag_correction(a)
    if a.collector not in COLLECTORS:
        raise EpistrapError(
            f"agent.collector={a.collector!r}: expected one of {', '.join(COLLECTORS)}"
        )
    _validate_lean(a)
    if a.lr <= 0:
        raise EpistrapError(f"agent.lr={a.lr}: must be > 0")
    validate_inputs(a)
    if not float(a.get("fall_penalty", 0.0)) >= 0:
        raise EpistrapError(f"agent.fall_penalty={a.get('fall_penalty')}: must be >= 0")
    if not 0.0 < float(a.gamma) < 1.0:
        raise EpistrapError(f"agent.gamma={a.gamma}: must be in (0, 1)")
    smooth = float(a.get("smooth_coeff", 0.0))
    if not smooth >= 0:
        raise EpistrapError(f"agent.smooth_coeff={a.get('smooth_coeff')}: must be >= 0")
    if smooth > 0 and not a.recurrent:
        raise EpistrapError(
            f"agent.smooth_coeff={smooth}: needs a recurrent agent (its minibatches are "
            "sequences; an MLP agent's are shuffled frames)"
        )
    if str(a.device).startswith("cuda") and not torch.cuda.is_available():
        raise EpistrapError(f"agent.device={a.device!r}: torch sees no CUDA device on this machine")


def _validate_lag_correction(a: DictConfig) -> None:
    lag = a.get("lag_correction", "none")
    if lag not in ("none", "decoupled"):
        raise EpistrapError(f"agent.lag_correction={lag!r}: expected none or decoupled")
    if lag == "decoupled" and a.get("impl", "fused") != "fused":
        raise EpistrapError("agent.lag_correction=decoupled: needs agent.impl=fused")
