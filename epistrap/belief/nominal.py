"""Innovation features (``belief.residuals``; paper Sec. 5.1, "a filter's innovations"): a small
nominal one-step model g(o_{t−1}, a) ≈ o_t − o_{t−1}, fit on the nominal transitions of the
training data and then frozen, turns the history into residuals

    r_t^k = (o_t − o_{t−1}) − g(o_{t−1}, a_{t−1−k}),   k = 0 … L−1  (L = ``action_lags``),

scaled per dim by the residual spread on nominal rows. Under nominal dynamics r^0 ≈ 0; under a
k-step action delay r^k ≈ 0 while r^0 is not; a heavier torso or a weaker gear leaves r^0
correlated with the action. The GRU then reads what the data says *against* the nominal model
instead of having to learn that model from the kind labels alone.

The model reads the raw features only (o_{t−1} = o_t − Δo_t, the action window), so it adds no
input beyond :data:`~epistrap.belief.features.INPUT_FIELDS`.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from epistrap.belief.features import FeatureSpec


def _slices(fs: FeatureSpec) -> tuple[slice, slice, slice]:
    d, a = fs.obs_dim, fs.act_dim
    start = d * (2 + int(fs.zero_flags))
    return slice(0, d), slice(d, 2 * d), slice(start, start + a * fs.action_lags)


class NominalModel(nn.Module):
    """g(o_{t−1}, a) -> Δo, in the belief's normalised feature units."""

    def __init__(self, fs: FeatureSpec, width: int = 128):
        super().__init__()
        self.fs = fs
        d, a = fs.obs_dim, fs.act_dim
        self.mlp = nn.Sequential(
            nn.Linear(d + a, width),
            nn.ELU(),
            nn.Linear(width, width),
            nn.ELU(),
            nn.Linear(width, d),
        )
        self.register_buffer("res_std", torch.ones(d))

    def residuals(self, x: torch.Tensor, mean: torch.Tensor, std: torch.Tensor) -> torch.Tensor:
        """``x [..., dim]`` raw features -> ``[..., L·d]`` scaled residuals (0 at t = 0)."""
        fs = self.fs
        so, sd, sa = _slices(fs)
        o_prev = x[..., so] - x[..., sd]
        hist = x[..., sa].reshape(*x.shape[:-1], fs.action_lags, fs.act_dim)
        on = ((o_prev - mean[so]) / std[so]).clamp(-10, 10)
        inp = torch.cat([on.unsqueeze(-2).expand(*hist.shape[:-1], fs.obs_dim), hist], -1)
        delta_n = (x[..., sd] - mean[sd]) / std[sd]
        r = (delta_n.unsqueeze(-2) - self.mlp(inp)) / self.res_std
        r = torch.where(x[..., -1:].unsqueeze(-1) > 0.5, torch.zeros_like(r), r)
        return r.clamp(-10, 10).reshape(*x.shape[:-1], fs.action_lags * fs.obs_dim)


def nominal_rows(rows: dict, start: np.ndarray, lens: np.ndarray, eps: np.ndarray) -> torch.Tensor:
    """Global indices of the rows t > 0 of episodes ``eps`` whose transition was nominal and
    whose o_{t−1}, o_t were unperturbed."""
    idx = np.concatenate([np.arange(start[e] + 1, start[e] + lens[e]) for e in eps])
    idx = torch.as_tensor(idx)
    ok = (rows["dyn"][idx] == 0) & (rows["obs_kind"][idx] == 0) & (rows["obs_kind"][idx - 1] == 0)
    return idx[ok]


def fit_nominal(net, rows: dict, idx: torch.Tensor, epochs: int = 8, seed: int = 0) -> float:
    """Fit ``net.nominal`` by MSE on rows ``idx`` (normalised Δo), then freeze it and set its
    residual scale; returns the final mean squared error (normalised units)."""
    model, fs = net.nominal, net.fs
    so, sd, sa = _slices(fs)
    x = rows["x"][idx]
    o_prev = ((x[:, so] - x[:, sd] - net.f_mean[so]) / net.f_std[so]).clamp(-10, 10)
    inp = torch.cat([o_prev, x[:, sa][:, : fs.act_dim]], -1)
    y = (x[:, sd] - net.f_mean[sd]) / net.f_std[sd]
    opt = torch.optim.Adam(model.mlp.parameters(), lr=1e-3)
    gen = torch.Generator().manual_seed(int(seed))
    for _ in range(int(epochs)):
        for b in torch.randperm(len(idx), generator=gen).split(1024):
            loss = ((model.mlp(inp[b]) - y[b]) ** 2).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
    with torch.no_grad():
        res = y - model.mlp(inp)
        model.res_std.copy_(res.std(0).clamp_min(1e-3))
    for p in model.parameters():
        p.requires_grad_(False)
    return float((res**2).mean())
