"""A trained actor from ``checkpoint.pt``, stepped on numpy observations of N envs at once.

Used by ``evaluate`` and ``calibrate``: observation normalisation is inside the actor, so raw
(agent-facing) observations go in and actions come out; the LSTM state is carried here.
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
from epistrap.agents.lstm_ppo import build_agent
from epistrap.utils import EpistrapError


class PolicyRunner:
    def __init__(self, actor, agent_cfg: Any, n_envs: int, deterministic: bool = True):
        self.actor, self.n = actor, int(n_envs)
        self.recurrent = bool(agent_cfg.recurrent)
        self.hidden = int(agent_cfg.lstm_hidden)
        self.mode = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
        self.state: dict[str, torch.Tensor] = {}
        self.is_init = torch.ones(self.n, 1, dtype=torch.bool)
        self.reset()

    def reset(self, envs: np.ndarray | None = None) -> None:
        """Start new episodes (all envs, or a boolean/index selection)."""
        if envs is None:
            self.is_init[:] = True
            self.state = {
                k: torch.zeros(self.n, 1, self.hidden)
                for k in ("recurrent_state_h_actor", "recurrent_state_c_actor")
            } if self.recurrent else {}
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
        if self.recurrent:
            self.state = {k: td["next", k] for k in self.state}
        self.is_init[:] = False
        return td["action"].numpy()


def load_actor(path, obs_dim: int | None = None, env_name: str | None = None):
    """(actor, agent_cfg, checkpoint dict). Names the mismatch if the checkpoint was trained on
    an env with another observation size."""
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
        agent["actor"].load_state_dict(ckpt["actor"])
    except RuntimeError as e:
        raise EpistrapError(f"checkpoint {str(path)!r}: actor weights do not fit its config ({str(e).splitlines()[0]})") from None
    agent["actor"].eval()
    return agent["actor"], agent_cfg, ckpt
