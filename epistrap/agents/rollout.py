"""One rollout engine for a trained policy outside the collector: ``evaluate``, κ pre-training
and ``calibrate`` step N plain gymnasium envs with it (training steps the same modules through
TorchRL's ``Collector``, which reads the same primers).

Recurrent state keys and shapes come from the module's own primers
(``get_primers_from_module``), never from names written here, so any registered memory works.
Observation normalisation is inside the actor: raw (agent-facing) observations go in.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from omegaconf import OmegaConf
from tensordict import TensorDict
from torchrl.data import Bounded
from torchrl.envs.utils import ExplorationType, set_exploration_type

from epistrap.agents.checkpoint import load_checkpoint
from epistrap.agents.networks import build_agent, memory_of
from epistrap.utils import EpistrapError


def recurrent_state_spec(module):
    """Composite spec of the recurrent state a module reads (empty Composite when it has none)."""
    from torchrl.data import Composite
    from torchrl.modules.utils import get_primers_from_module

    primer = get_primers_from_module(module, warn=False)
    return primer.primers if primer is not None else Composite()


class PolicyRunner:
    """``act(obs [N, obs_dim]) -> actions [N, act_dim]``, carrying each env's recurrent state.
    ``reset()`` starts new episodes in all envs, ``reset(envs)`` in some (they get ``is_init``,
    which makes the memory restart from zeros at their next step)."""

    def __init__(self, actor, n_envs: int, deterministic: bool = True):
        self.actor, self.n = actor, int(n_envs)
        self.spec = recurrent_state_spec(actor)
        self.mode = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
        self.state: dict[str, torch.Tensor] = {}
        self.is_init = torch.ones(self.n, 1, dtype=torch.bool)
        self.reset()

    def reset(self, envs: np.ndarray | None = None) -> None:
        if envs is None:
            self.is_init[:] = True
            self.state = {k: self.spec[k].zero().expand(self.n, *self.spec[k].shape).clone()
                          for k in self.spec.keys(True, True)}
        else:
            self.is_init[torch.as_tensor(envs)] = True

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        td = TensorDict(
            {"observation": torch.as_tensor(np.asarray(obs), dtype=torch.float32), "is_init": self.is_init.clone(), **self.state},
            batch_size=[self.n],
        )
        with set_exploration_type(self.mode):
            td = self.actor(td)
        self.state = {k: td["next", k] for k in self.state}
        self.is_init[:] = False
        return td["action"].numpy()


def load_actor(path, obs_dim: int | None = None, env_name: str | None = None):
    """(actor, agent_cfg, checkpoint dict) from ``checkpoint.pt``. Names the mismatch if the
    checkpoint was trained on an env with another observation size."""
    ckpt = load_checkpoint(path)
    if obs_dim is not None and int(ckpt["obs_dim"]) != int(obs_dim):
        trained = ckpt["config"].get("env", {}).get("gym_id", "?")
        raise EpistrapError(
            f"checkpoint {str(path)!r} was trained on {trained} (obs dim {ckpt['obs_dim']}), "
            f"but env {env_name} has obs dim {obs_dim}"
        )
    agent_cfg = OmegaConf.create(ckpt["config"]["agent"])
    act_dim = int(ckpt.get("action_dim", 0))
    low = torch.tensor(ckpt.get("action_low", [-1.0] * act_dim), dtype=torch.float32).reshape(-1)[-act_dim:]
    high = torch.tensor(ckpt.get("action_high", [1.0] * act_dim), dtype=torch.float32).reshape(-1)[-act_dim:]
    spec = Bounded(low=low, high=high, shape=(act_dim,))
    agent = build_agent(agent_cfg, int(ckpt["obs_dim"]), spec)
    try:
        agent.actor.load_state_dict(ckpt["actor"])
    except RuntimeError as e:
        raise EpistrapError(f"checkpoint {str(path)!r}: actor weights do not fit its config "
                            f"(memory {memory_of(agent_cfg)}: {str(e).splitlines()[0][:160]})") from None
    agent.actor.eval()
    return agent.actor, agent_cfg, ckpt
