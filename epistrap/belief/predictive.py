"""A θ-conditioned one-step predictive model p(o_{t+1} | o_t, a_t … a_{t−H+1}, θ) (issue #21,
item 2; paper Sec. 3's π_DIS = argmax_a I(θ; o_{t+1} | b_t, a)): a Gaussian MLP on Δo, fitted on
the belief's training rollouts (``epistrap train-belief``'s ``data.npz``: randomised θ from the
prior, the true θ from the privileged channel at training time only). At run time it sees what
the agent sees — o_t, its own recent actions — plus θ values *sampled from the belief*, never
the simulator or the privileged channel.

:func:`expected_information` scores candidate actions by a BALD-style estimate of I(θ; o_{t+1}):
for M posterior samples θ_m, ½ Σ_d log(1 + Var_m[μ_d(a, θ_m)] / E_m[σ²_d(a, θ_m)]) over the
observation dims the belief does not think hidden — the disagreement of the predicted next
observation across plausible θ relative to the predicted noise (Houlsby et al. 2011).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from torch import nn

FORMAT = "epistrap-theta-model-1"
HISTORY = 4  # a_t … a_{t-3}: the action that lands under a delay of up to 3 steps


def theta_features(theta: np.ndarray, max_delay: int) -> np.ndarray:
    """θ ``[..., K]`` (belief units: action_delay steps, then scales) -> delay one-hot
    ``[0..max_delay]`` and log scales."""
    theta = np.asarray(theta, dtype=np.float64)
    steps = np.clip(np.rint(theta[..., 0]), 0, max_delay).astype(int)
    onehot = np.eye(max_delay + 1)[steps]
    logs = np.log(np.maximum(theta[..., 1:], 1e-6))
    return np.concatenate([onehot, logs], axis=-1).astype(np.float32)


class ThetaModel(nn.Module):
    """Gaussian MLP: [o_t, a_t..a_{t-H+1}, θ features] -> (mean, log var) of Δo, standardised."""

    def __init__(self, obs_dim: int, act_dim: int, theta_dim: int, hidden: int = 256):
        super().__init__()
        self.obs_dim, self.act_dim, self.theta_dim = obs_dim, act_dim, theta_dim
        n_in = obs_dim + HISTORY * act_dim + theta_dim
        self.net = nn.Sequential(nn.Linear(n_in, hidden), nn.SiLU(), nn.Linear(hidden, hidden),
                                 nn.SiLU(), nn.Linear(hidden, 2 * obs_dim))  # fmt: skip
        for name, size in (("x_mu", n_in), ("x_sd", n_in), ("y_mu", obs_dim), ("y_sd", obs_dim)):
            self.register_buffer(name, torch.zeros(size) if "mu" in name else torch.ones(size))

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(mean, variance) of Δo in the raw units."""
        out = self.net((x - self.x_mu) / self.x_sd)
        mean, logvar = out.chunk(2, -1)
        logvar = logvar.clamp(-10.0, 4.0)
        return mean * self.y_sd + self.y_mu, logvar.exp() * self.y_sd**2


def transitions(data: dict, max_delay: int) -> tuple[np.ndarray, np.ndarray]:
    """(inputs, Δo targets) of every in-episode transition whose o_t and o_{t+1} carry no
    observation fault (the model predicts the true sensors)."""
    xs, ys = [], []
    act_dim = data["act"].shape[1]
    for start, length in zip(data["ep_start"], data["ep_len"], strict=True):
        obs = data["obs"][start : start + length]
        act = data["act"][start : start + length]
        theta = data["theta"][start : start + length]
        clean = data["obs_kind"][start : start + length] == 0
        hist = np.concatenate([np.zeros((HISTORY - 1, act_dim), np.float32), act])
        lags = np.concatenate([hist[HISTORY - 1 - k : HISTORY - 1 - k + length]
                               for k in range(HISTORY)], axis=1)  # fmt: skip
        ok = clean[:-1] & clean[1:]
        x = np.concatenate([obs[:-1], lags[:-1], theta_features(theta[1:], max_delay)], 1)
        xs.append(x[ok])
        ys.append((obs[1:] - obs[:-1])[ok])
    return np.concatenate(xs).astype(np.float32), np.concatenate(ys).astype(np.float32)


def fit(data: dict, max_delay: int, epochs: int = 4, seed: int = 0, batch: int = 1024):
    """A fitted :class:`ThetaModel` and its held-out (last 10 % of rows) mean Gaussian NLL."""
    x, y = transitions(data, max_delay)
    gen = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)
    n_val = max(1, len(x) // 10)
    xt, yt = torch.as_tensor(x[:-n_val]), torch.as_tensor(y[:-n_val])
    model = ThetaModel(data["obs"].shape[1], data["act"].shape[1], x.shape[1] - data["obs"].shape[1]
                       - HISTORY * data["act"].shape[1])  # fmt: skip
    model.x_mu.copy_(xt.mean(0))
    model.x_sd.copy_(xt.std(0).clamp_min(1e-3))
    model.y_mu.copy_(yt.mean(0))
    model.y_sd.copy_(yt.std(0).clamp_min(1e-3))
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    for _ in range(epochs):
        for idx in torch.randperm(len(xt), generator=gen).split(batch):
            loss = nll(model, xt[idx], yt[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
    with torch.no_grad():
        val = float(nll(model, torch.as_tensor(x[-n_val:]), torch.as_tensor(y[-n_val:])))
    return model.eval(), val


def nll(model: ThetaModel, x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """Mean Gaussian NLL per dim, in standardised units (constant dropped)."""
    mean, var = model(x)
    z = (y - mean) / model.y_sd
    v = var / model.y_sd**2
    return 0.5 * (z**2 / v + v.log()).mean()


def save(model: ThetaModel, path: Path, extra: dict) -> None:
    import io

    from epistrap.utils import atomic_write_bytes

    buf = io.BytesIO()
    torch.save({"format": FORMAT, "state": model.state_dict(), "obs_dim": model.obs_dim,
                "act_dim": model.act_dim, "theta_dim": model.theta_dim, **extra}, buf)  # fmt: skip
    atomic_write_bytes(Path(path), buf.getvalue())


def load(path: Path) -> ThetaModel:
    from epistrap.belief.api import read_checkpoint

    ckpt = read_checkpoint(path, FORMAT, "θ model")
    model = ThetaModel(ckpt["obs_dim"], ckpt["act_dim"], ckpt["theta_dim"])
    model.load_state_dict(ckpt["state"])
    return model.eval()


def sample_theta(post, m: int, rng: np.random.Generator, dense: bool = False) -> np.ndarray:
    """``[N, M, K]`` θ samples from the posterior (kind, then its delay or mixture scale; the
    other components nominal), in belief units. ``dense``: draw every kind's numbers even where
    no sample picked it, so each row consumes the same count of draws per call (with a
    per-row ``rng``, :class:`epistrap.regime.dis_theta.RowGenerators`)."""
    n, kinds = post.n, post.dyn_kinds
    out = np.zeros((n, m, len(kinds) - 1))
    out[..., 1:] = 1.0
    u = rng.random((n, m, 1))
    kind = (u > np.cumsum(post.p_kind, 1)[:, None, :]).sum(-1).clip(max=len(kinds) - 1)
    for j, name in enumerate(kinds[1:], start=1):
        rows = kind == j
        if not rows.any() and not dense:
            continue
        if name == "action_delay":
            cdf = np.cumsum(post.delay_probs, 1)[:, None, :]
            steps = 1 + (rng.random((n, m, 1)) > cdf).sum(-1).clip(max=cdf.shape[-1] - 1)
            out[..., 0] = np.where(rows, steps, out[..., 0])
            continue
        w, mu, sd = post.scale_w[name], post.scale_mu[name], post.scale_sigma[name]
        comp = (
            (rng.random((n, m, 1)) > np.cumsum(w, 1)[:, None, :]).sum(-1).clip(max=w.shape[1] - 1)
        )
        mu_c, sd_c = np.take_along_axis(mu, comp, 1), np.take_along_axis(sd, comp, 1)
        val = np.exp(mu_c + sd_c * rng.standard_normal((n, m)))
        col = kinds.index(name) - 1
        out[..., col] = np.where(rows, val, out[..., col])
    return out


@torch.no_grad()
def expected_information(model: ThetaModel, obs, lags, theta_samples, visible, max_delay: int):
    """BALD-style I(θ; o_{t+1}) per env ``[N]`` of the action history ``lags [N, H·a]`` (the
    candidate first), for θ samples ``[N, M, K]`` and visible-dim weights ``[N, d]``."""
    n, m, _ = theta_samples.shape
    feats = theta_features(theta_samples, max_delay)
    x = np.concatenate([np.repeat(obs[:, None], m, 1), np.repeat(lags[:, None], m, 1), feats], -1)
    mean, var = model(torch.as_tensor(x, dtype=torch.float32).reshape(n * m, -1))
    mean, var = mean.reshape(n, m, -1).numpy(), var.reshape(n, m, -1).numpy()
    ratio = mean.var(1) / np.maximum(var.mean(1), 1e-12)
    return 0.5 * (np.log1p(ratio) * visible).sum(1)


class ActionHistory:
    """The actions an agent executed at t − 1 … t − H + 1 per env: ``lags(a_t)`` is the model's
    action input ``[N, H·a]`` for a candidate a_t, ``record(a_t)`` moves the window on."""

    def __init__(self, n: int, act_dim: int):
        self.sent = np.zeros((n, HISTORY - 1, act_dim), np.float32)

    def lags(self, act) -> np.ndarray:
        return np.concatenate([np.asarray(act, np.float32), self.sent.reshape(len(self.sent), -1)],
                              1)  # fmt: skip

    def record(self, act) -> None:
        self.sent = np.concatenate([np.asarray(act, np.float32)[:, None], self.sent[:, :-1]], 1)
