"""Running normalisers: observations (inside the policy) and rewards (CleanRL's NormalizeReward)."""

from __future__ import annotations

import torch
from torch import nn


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

    def __init__(self, dim: int, clip: float = 10.0, eps: float = 1e-8, raw_tail: int = 0):
        super().__init__()
        # raw_tail: the last columns pass as they are (agent.norm_features=false; their
        # statistics are still kept, so the state dict is the same either way)
        self.clip, self.eps, self.raw_tail = clip, eps, int(raw_tail)
        self.register_buffer("mean", torch.zeros(dim))
        self.register_buffer("var", torch.ones(dim))
        self.register_buffer("count", torch.tensor(1e-4))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        z = ((obs - self.mean) / torch.sqrt(self.var + self.eps)).clamp(-self.clip, self.clip)
        if self.raw_tail:
            z = torch.cat([z[..., : -self.raw_tail], obs[..., -self.raw_tail :]], -1)
        return z

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        x = x.reshape(-1, x.shape[-1]).double()
        mean, var, count = merge_moments(
            self.mean.double(),
            self.var.double(),
            self.count.double(),
            x.mean(0),
            x.var(0, unbiased=False),
            x.shape[0],
        )
        self.mean.copy_(mean.float())
        self.var.copy_(var.float())
        self.count.copy_(count.float())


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
            self.mean,
            self.var,
            self.count,
            x.mean().item(),
            x.var(unbiased=False).item(),
            x.numel(),
        )
        return reward / (self.var**0.5 + self.eps)

    def state_dict(self) -> dict:
        return {"mean": self.mean, "var": self.var, "count": self.count, "ret": self.ret}

    def load_state_dict(self, s: dict) -> None:
        self.mean, self.var, self.count, self.ret = s["mean"], s["var"], s["count"], s["ret"]
