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
    """g(o_{t−1}, a) -> Δo, in the belief's normalised feature units. ``masks``: g also reads
    which dims of o_{t−1} read exactly 0 (their values zeroed) and was fit with the training
    data's hidden-dim patterns dropped at random, so a masked sensor leaves the other dims'
    residuals intact; residuals of dims that read 0 are set to 0."""

    def __init__(self, fs: FeatureSpec, width: int = 128, masks: bool = False):
        super().__init__()
        self.fs, self.masks = fs, bool(masks)
        d, a = fs.obs_dim, fs.act_dim
        self.mlp = nn.Sequential(
            nn.Linear(d * (1 + int(self.masks)) + a, width),
            nn.ELU(),
            nn.Linear(width, width),
            nn.ELU(),
            nn.Linear(width, d),
        )
        self.register_buffer("res_std", torch.ones(d))

    def inputs(self, o_prev_n: torch.Tensor, m: torch.Tensor, a: torch.Tensor) -> torch.Tensor:
        """The MLP's input from normalised o_{t−1}, its 0/1 hidden flags ``m`` and an action."""
        if not self.masks:
            return torch.cat([o_prev_n, a], -1)
        return torch.cat([o_prev_n * (1 - m), m, a], -1)

    def residuals(self, x: torch.Tensor, mean: torch.Tensor, std: torch.Tensor) -> torch.Tensor:
        """``x [..., dim]`` raw features -> ``[..., L·d]`` scaled residuals (0 at t = 0)."""
        fs = self.fs
        so, sd, sa = _slices(fs)
        o_prev = x[..., so] - x[..., sd]
        m = (o_prev == 0).to(x.dtype)
        hist = x[..., sa].reshape(*x.shape[:-1], fs.action_lags, fs.act_dim)
        on = ((o_prev - mean[so]) / std[so]).clamp(-10, 10)
        rep = (*hist.shape[:-1], fs.obs_dim)
        inp = self.inputs(on.unsqueeze(-2).expand(rep), m.unsqueeze(-2).expand(rep), hist)
        delta_n = (x[..., sd] - mean[sd]) / std[sd]
        r = (delta_n.unsqueeze(-2) - self.mlp(inp)) / self.res_std
        if self.masks:
            hidden = ((m > 0) | (x[..., so] == 0)).unsqueeze(-2)
            r = torch.where(hidden, torch.zeros_like(r), r)
        r = torch.where(x[..., -1:].unsqueeze(-1) > 0.5, torch.zeros_like(r), r)
        return r.clamp(-10, 10).reshape(*x.shape[:-1], fs.action_lags * fs.obs_dim)


def nominal_rows(rows: dict, start: np.ndarray, lens: np.ndarray, eps: np.ndarray) -> torch.Tensor:
    """Global indices of the rows t > 0 of episodes ``eps`` whose transition was nominal and
    whose o_{t−1}, o_t were unperturbed."""
    idx = np.concatenate([np.arange(start[e] + 1, start[e] + lens[e]) for e in eps])
    idx = torch.as_tensor(idx)
    ok = (rows["dyn"][idx] == 0) & (rows["obs_kind"][idx] == 0) & (rows["obs_kind"][idx - 1] == 0)
    return idx[ok]


def _drop(patterns: torch.Tensor, n: int, d: int, gen: torch.Generator) -> torch.Tensor:
    """``[n, d]`` 0/1 masks: none for half the rows, else one of the data's hidden patterns."""
    if not len(patterns):
        return torch.zeros(n, d)
    pick = patterns[torch.randint(len(patterns), (n,), generator=gen)]
    return pick * (torch.rand(n, 1, generator=gen) < 0.5)


def fit_nominal(net, rows: dict, idx: torch.Tensor, epochs: int = 8, seed: int = 0) -> float:
    """Fit ``net.nominal`` by MSE on rows ``idx`` (normalised Δo; with ``masks``, on the dims a
    drawn pattern leaves visible), then freeze it and set its residual scale; returns the final
    mean squared error (normalised units, no dims dropped)."""
    model, fs = net.nominal, net.fs
    so, sd, sa = _slices(fs)
    x = rows["x"][idx]
    o_prev = ((x[:, so] - x[:, sd] - net.f_mean[so]) / net.f_std[so]).clamp(-10, 10)
    act = x[:, sa][:, : fs.act_dim]
    y = (x[:, sd] - net.f_mean[sd]) / net.f_std[sd]
    opt = torch.optim.Adam(model.mlp.parameters(), lr=1e-3)
    gen = torch.Generator().manual_seed(int(seed))
    hid = rows["hidden"]
    patterns = torch.unique(hid[hid.sum(1) > 0], dim=0).float() if model.masks else hid[:0]
    for _ in range(int(epochs)):
        for b in torch.randperm(len(idx), generator=gen).split(1024):
            m = _drop(patterns, len(b), fs.obs_dim, gen) if model.masks else 0 * o_prev[b]
            err = (model.mlp(model.inputs(o_prev[b], m, act[b])) - y[b]) ** 2
            loss = (err * (1 - m)).sum() / (1 - m).sum().clamp_min(1)
            opt.zero_grad()
            loss.backward()
            opt.step()
    with torch.no_grad():
        res = y - model.mlp(model.inputs(o_prev, torch.zeros_like(o_prev), act))
        model.res_std.copy_(res.std(0).clamp_min(1e-3))
    for p in model.parameters():
        p.requires_grad_(False)
    return float((res**2).mean())
