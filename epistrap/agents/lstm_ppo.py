"""LSTM-PPO (and its MLP ablation) as TorchRL modules.

Actor: observation -> LSTMModule -> MLP -> loc, state-independent scale -> TanhNormal.
Critic: observation -> its own LSTMModule -> MLP -> state_value.
Both LSTMs keep their states in the tensordict (``recurrent_state_{h,c}_{actor,critic}``); the
env gets their primers so the collector carries them step to step, and losses run under
``set_recurrent_mode(True)`` over whole sequences.
"""

from __future__ import annotations

from typing import Any

import torch
from tensordict.nn import (
    AddStateIndependentNormalScale,
    TensorDictModule,
    TensorDictSequential,
)
from torch import nn
from torchrl.modules import MLP, LSTMModule, ProbabilisticActor, TanhNormal, ValueOperator


def merge_moments(mean, var, count, b_mean, b_var, b_count):
    """Chan et al.'s parallel update of (mean, var, count) with a batch's moments (works on
    floats and tensors alike)."""
    delta, tot = b_mean - mean, count + b_count
    new_mean = mean + delta * b_count / tot
    new_var = (var * count + b_var * b_count + delta**2 * count * b_count / tot) / tot
    return new_mean, new_var, tot


class RunningObsNorm(nn.Module):
    """Running mean/std observation normaliser living *in the policy* (not the env), so it
    travels with the weights to collector workers and checkpoints, and evaluation feeds raw
    observations. Statistics are updated by the trainer after each PPO update (``update``), so
    with the sync collector a batch is scored with the normalisation that collected it (with
    ``collector=async`` the worker may run one weight version, stats included, behind)."""

    def __init__(self, dim: int, clip: float = 10.0, eps: float = 1e-8):
        super().__init__()
        self.clip, self.eps = clip, eps
        self.register_buffer("mean", torch.zeros(dim))
        self.register_buffer("var", torch.ones(dim))
        self.register_buffer("count", torch.tensor(1e-4))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return ((obs - self.mean) / torch.sqrt(self.var + self.eps)).clamp(-self.clip, self.clip)

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        x = x.reshape(-1, x.shape[-1]).double()
        mean, var, count = merge_moments(self.mean.double(), self.var.double(), self.count.double(),
                                         x.mean(0), x.var(0, unbiased=False), x.shape[0])
        self.mean.copy_(mean.float())
        self.var.copy_(var.float())
        self.count.copy_(count.float())


def _lstm(obs_dim: int, hidden: int, tag: str) -> LSTMModule:
    return LSTMModule(
        input_size=obs_dim,
        hidden_size=hidden,
        in_keys=["observation_norm", f"recurrent_state_h_{tag}", f"recurrent_state_c_{tag}"],
        out_keys=[f"embed_{tag}", ("next", f"recurrent_state_h_{tag}"), ("next", f"recurrent_state_c_{tag}")],
    )


def _mlp(in_dim: int, out_dim: int, cells: list[int], gain: float) -> MLP:
    mlp = MLP(in_features=in_dim, out_features=out_dim, num_cells=list(cells), activation_class=nn.Tanh)
    for layer in mlp.modules():
        if isinstance(layer, nn.Linear):  # CleanRL init: orthogonal, small last layer
            nn.init.orthogonal_(layer.weight, 2**0.5)
            nn.init.zeros_(layer.bias)
    last = [m for m in mlp.modules() if isinstance(m, nn.Linear)][-1]
    nn.init.orthogonal_(last.weight, gain)
    return mlp


def build_agent(agent_cfg: Any, obs_dim: int, action_spec) -> dict[str, Any]:
    """Return {actor, critic, lstms, policy, obs_norm} where ``policy`` (actor then critic) is
    what the collector runs, so both LSTMs' states are stored at every step. Actor and critic
    share one ``RunningObsNorm`` (identity when ``normalize_obs`` is false)."""
    act_dim = action_spec.shape[-1]
    recurrent = bool(agent_cfg.recurrent)
    cells = list(agent_cfg.mlp_hidden)
    obs_norm = RunningObsNorm(obs_dim) if agent_cfg.normalize_obs else nn.Identity()
    norm = TensorDictModule(obs_norm, in_keys=["observation"], out_keys=["observation_norm"])
    lstms = []
    if recurrent:
        h = int(agent_cfg.lstm_hidden)
        lstm_a, lstm_c = _lstm(obs_dim, h, "actor"), _lstm(obs_dim, h, "critic")
        lstms = [lstm_a, lstm_c]
        a_in, c_in, a_dim = "embed_actor", "embed_critic", h
    else:
        a_in, c_in, a_dim = "observation_norm", "observation_norm", obs_dim

    loc_net = TensorDictModule(
        nn.Sequential(
            _mlp(a_dim, act_dim, cells, gain=0.01),
            AddStateIndependentNormalScale(act_dim, scale_lb=1e-4, init_value=float(agent_cfg.init_log_std)),
        ),
        in_keys=[a_in],
        out_keys=["loc", "scale"],
    )
    actor_body = TensorDictSequential(norm, lstms[0], loc_net) if recurrent else TensorDictSequential(norm, loc_net)
    actor = ProbabilisticActor(
        actor_body,
        in_keys=["loc", "scale"],
        spec=action_spec,
        distribution_class=TanhNormal,
        distribution_kwargs={"low": action_spec.space.low, "high": action_spec.space.high, "tanh_loc": False},
        return_log_prob=True,
    )
    value_head = ValueOperator(_mlp(a_dim, 1, cells, gain=1.0), in_keys=[c_in])
    critic = TensorDictSequential(norm, lstms[1], value_head) if recurrent else TensorDictSequential(norm, value_head)
    policy = TensorDictSequential(actor, critic)
    return {"actor": actor, "critic": critic, "lstms": lstms, "policy": policy, "obs_norm": obs_norm}


class RunningReturnScaler:
    """CleanRL/gymnasium NormalizeReward: divide rewards by the running std of the discounted
    return, updated on each collected batch (keeps the env's raw reward for logging)."""

    def __init__(self, gamma: float, eps: float = 1e-8):
        self.gamma, self.eps = gamma, eps
        self.mean, self.var, self.count = 0.0, 1.0, 1e-4
        self.ret: torch.Tensor | None = None

    def __call__(self, reward: torch.Tensor, done: torch.Tensor) -> torch.Tensor:
        """reward, done: [envs, time, 1]."""
        n_env, n_t = reward.shape[:2]
        if self.ret is None or self.ret.shape[0] != n_env:
            self.ret = torch.zeros(n_env, 1)
        rets = torch.empty_like(reward)
        for t in range(n_t):
            self.ret = self.ret * self.gamma + reward[:, t]
            rets[:, t] = self.ret
            self.ret = self.ret * (~done[:, t]).float()
        x = rets.reshape(-1).double()
        self.mean, self.var, self.count = merge_moments(
            self.mean, self.var, self.count, x.mean().item(), x.var(unbiased=False).item(), x.numel())
        return reward / (self.var**0.5 + self.eps)

    def state_dict(self) -> dict:
        return {"mean": self.mean, "var": self.var, "count": self.count, "ret": self.ret}

    def load_state_dict(self, s: dict) -> None:
        self.mean, self.var, self.count, self.ret = s["mean"], s["var"], s["count"], s["ret"]


def set_torch_threads(n: int) -> None:
    if n and n > 0:
        torch.set_num_threads(int(n))
