"""The learning pieces of MaxInfo-PPO (#10), each small and testable on its own.

- :class:`PIDLagrangian` — λ of the constraint E[R_risk − δ(κ)] ≤ 0 (Stooke, Achiam & Abbeel
  2020, "Responsive Safety in RL by PID Lagrangian Methods"; OmniSafe's CPPOPID update).
- :class:`InfoGainModel` — MaxInfoRL's information gain: an online ensemble whose members
  predict mean and variance of Δo (Gaussian NLL), ``IG = mean_j log(1 + σ²_epi,j / σ²_ale,j)``
  with σ_epi,j the std of the members' means and σ²_ale,j their mean predicted variance
  (Sukhija et al. 2024, sukhijab/maxinforl). One batched ``[members, in, out]`` layer.
- :class:`RunningMoments` — running mean/std (Chan's merge) for the IG normaliser.
- :class:`TrainKappa` — κ while the agent learns: the paper's frozen ensemble, re-fitted every
  N batches on the latest *nominal* transitions (pre-onset or stressor-free, by the trainer's
  privileged ``nominal`` flag), streamed over each batch as ``evaluate`` streams an episode.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np
import torch

from epistrap.kappa.ensemble import BatchedEnsemble
from epistrap.policy.normalizers import merge_moments


class PIDLagrangian:
    """``update(cost, budget) -> λ``; cost and budget in the same (per-horizon) units.

    e = cost − budget; I ← max(0, I + K_i e); P ← EMA(e); D ← max(0, EMA(cost) − EMA(cost) of
    ``d_delay`` updates ago); λ = min(λ_max, max(0, K_p P + I + K_d D)). I starts at λ₀."""

    def __init__(
        self, kp=0.1, ki=0.01, kd=0.01, d_delay=10, ema=0.95, lambda_init=0.001, lambda_max=100.0
    ):
        self.kp, self.ki, self.kd, self.ema, self.lambda_max = (
            float(kp),
            float(ki),
            float(kd),
            float(ema),
            float(lambda_max),
        )
        self.d_delay = int(d_delay)
        self.i_term, self.p_term, self.cost_ema = float(lambda_init), 0.0, 0.0
        self.cost_hist: deque = deque([0.0], maxlen=self.d_delay)
        self.value = float(lambda_init)

    def update(self, cost: float, budget: float) -> float:
        error = float(cost) - float(budget)
        self.i_term = max(0.0, self.i_term + self.ki * error)
        self.p_term = self.ema * self.p_term + (1 - self.ema) * error
        self.cost_ema = self.ema * self.cost_ema + (1 - self.ema) * float(cost)
        d_term = max(0.0, self.cost_ema - self.cost_hist[0])
        self.value = min(
            self.lambda_max, max(0.0, self.kp * self.p_term + self.i_term + self.kd * d_term)
        )
        self.cost_hist.append(self.cost_ema)
        return self.value

    def state_dict(self) -> dict[str, Any]:
        return {
            "i": self.i_term,
            "p": self.p_term,
            "cost_ema": self.cost_ema,
            "hist": list(self.cost_hist),
            "value": self.value,
        }

    def load_state_dict(self, s: dict[str, Any]) -> None:
        self.i_term, self.p_term, self.cost_ema, self.value = (
            s["i"],
            s["p"],
            s["cost_ema"],
            s["value"],
        )
        self.cost_hist = deque(s["hist"], maxlen=self.d_delay)


class RunningMoments:
    """Running mean / variance of a scalar stream (floats; Chan's parallel merge)."""

    def __init__(self):
        self.mean, self.var, self.count = 0.0, 1.0, 1e-4

    def update(self, x: torch.Tensor) -> None:
        x = x.reshape(-1).double()
        if x.numel():
            self.mean, self.var, self.count = merge_moments(
                self.mean,
                self.var,
                self.count,
                x.mean().item(),
                x.var(unbiased=False).item(),
                x.numel(),
            )

    def normalise(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / (self.var**0.5 + 1e-8)

    def state_dict(self) -> dict[str, float]:
        return {"mean": self.mean, "var": self.var, "count": self.count}

    def load_state_dict(self, s: dict[str, float]) -> None:
        self.mean, self.var, self.count = s["mean"], s["var"], s["count"]


def info_gain(mean: torch.Tensor, var: torch.Tensor) -> torch.Tensor:
    """MaxInfoRL's IG from member means and variances ``[M, B, d]`` -> ``[B]``: 0 when the
    members agree, growing with their disagreement at fixed aleatoric variance."""
    epistemic = mean.var(0, unbiased=False)
    aleatoric = var.mean(0).clamp_min(1e-8)
    return torch.log1p(epistemic / aleatoric).mean(-1)


class InfoGainModel:
    """Online probabilistic ensemble over (o, a) -> Δo with a replay ring buffer. ``info_gain``
    scores transitions before the model has learned from them; ``learn`` adds them and takes
    ``steps`` AdamW steps (each member on its own random rows: an online bootstrap)."""

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        members=5,
        hidden=128,
        lr=1e-3,
        steps=20,
        batch=256,
        buffer=50000,
        seed=0,
    ):
        self.obs_dim, self.act_dim = int(obs_dim), int(act_dim)
        self.model = BatchedEnsemble(
            obs_dim + act_dim, obs_dim, members, hidden, seed, probabilistic=True
        )
        self.opt = torch.optim.AdamW(self.model.parameters(), lr=lr, weight_decay=1e-5)
        self.steps, self.batch, self.cap = int(steps), int(batch), int(buffer)
        self.buf_x = torch.zeros(self.cap, obs_dim + act_dim)
        self.buf_y = torch.zeros(self.cap, obs_dim)
        self.n, self.pos, self.fitted = 0, 0, False
        self.gen = torch.Generator().manual_seed(int(seed) + 7)

    def _xy(self, obs, act, next_obs):
        return torch.cat([obs, act], -1).reshape(-1, self.obs_dim + self.act_dim), (
            next_obs - obs
        ).reshape(-1, self.obs_dim)

    @torch.no_grad()
    def info_gain(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        """IG per row of ``obs [..., d]``, ``act [..., a]`` (0 before the first ``learn``)."""
        shape = obs.shape[:-1]
        if not self.fitted:
            return torch.zeros(shape)
        x = torch.cat([obs, act], -1).reshape(-1, self.obs_dim + self.act_dim)
        mean, var = self.model.predict_dist_normalised(x)
        return info_gain(mean, var).reshape(shape)

    def learn(self, obs, act, next_obs, keep=None) -> float:
        x, y = self._xy(obs.float(), act.float(), next_obs.float())
        if keep is not None:
            x, y = x[keep.reshape(-1)], y[keep.reshape(-1)]
        if not self.fitted:  # normalisers from the first batch (in- and output scales), then fixed
            self.model.fit_normalisers(x, y)
            self.fitted = True
        n = x.shape[0]
        keep = slice(max(0, n - self.cap), n)  # more rows than the buffer holds: the last cap win
        idx = ((self.pos + torch.arange(n)) % self.cap)[keep]
        self.buf_x[idx], self.buf_y[idx] = x[keep], y[keep]
        self.pos, self.n = int((self.pos + n) % self.cap), min(self.n + n, self.cap)
        loss_value = float("nan")
        m = self.model
        for _ in range(self.steps):
            rows = torch.randint(
                0, self.n, (m.members, min(self.batch, self.n)), generator=self.gen
            )
            xn, yn = m.normalise_inputs(self.buf_x[rows]), m.normalise_targets(self.buf_y[rows])
            mean, logvar = m.forward_dist(xn)
            loss = ((mean - yn) ** 2 * torch.exp(-logvar) + logvar).mean(dim=(1, 2)).sum()
            loss = loss + 0.01 * (m.max_logvar.sum() - m.min_logvar.sum()) / m.out_dim
            self.opt.zero_grad(set_to_none=True)
            loss.backward()
            self.opt.step()
            loss_value = loss.item() / m.members
        return loss_value

    def state_dict(self) -> dict[str, Any]:
        """Weights, optimiser and normalisers (the replay buffer is not saved: it refills)."""
        return {
            "model": self.model.state_dict(),
            "opt": self.opt.state_dict(),
            "fitted": self.fitted,
            "gen": self.gen.get_state(),
        }

    def load_state_dict(self, s: dict[str, Any]) -> None:
        self.model.load_state_dict(s["model"])
        self.opt.load_state_dict(s["opt"])
        self.fitted = bool(s["fitted"])
        self.gen.set_state(s["gen"])


class TrainKappa:
    """Training-time κ (σ_θ of the paper's frozen ensemble; σ_s is 0: the agent is told nothing
    about the stressor, and a randomised episode's masks are the sampler's secret).

    The agent's own nominal dynamics change while it learns (its gait, hence the state
    distribution the ensemble saw), so the ensemble is re-fitted every ``refit_every`` batches
    on the latest ``t_pre`` nominal transitions; between fits it is frozen, as in the paper.
    Before the first fit κ is 0 (Low)."""

    def __init__(
        self, kappa_cfg: Any, obs_dim: int, act_dim: int, n_envs: int, refit_every: int = 25
    ):
        from epistrap.kappa.estimator import validate_kappa_config

        self.cfg = validate_kappa_config(kappa_cfg)
        self.obs_dim, self.act_dim, self.n_envs, self.refit_every = (
            int(obs_dim),
            int(act_dim),
            int(n_envs),
            int(refit_every),
        )
        self.est = None
        self.segments: deque = deque()  # (obs [L+1, d], act [L, a]) nominal pieces, newest last
        self.rows, self.fits, self.batches = 0, 0, 0

    def _fit(self) -> None:
        from epistrap.kappa import make_estimator

        obs_eps = [o for o, _ in self.segments]
        act_eps = [a for _, a in self.segments]
        est = make_estimator(self.cfg, self.obs_dim, self.act_dim)
        est.pretrain(obs_eps[::-1], act_eps[::-1])  # newest first: pretrain keeps the first t_pre
        est.reset(self.n_envs)
        self.est, self.fits = est, self.fits + 1

    def add_nominal(self, obs, act, next_obs, nominal, is_init) -> None:
        """Cut each env's rollout ``[N, T, ·]`` into nominal pieces (restarting at episode
        starts)."""
        obs, act, nxt = (np.asarray(x, dtype=np.float64) for x in (obs, act, next_obs))
        nominal, is_init = np.asarray(nominal, dtype=bool), np.asarray(is_init, dtype=bool)
        for i in range(obs.shape[0]):
            t, T = 0, obs.shape[1]
            while t < T:
                if not nominal[i, t]:
                    t += 1
                    continue
                end = t + 1
                while end < T and nominal[i, end] and not is_init[i, end]:
                    end += 1
                if end - t >= 3:  # the features need two steps of history
                    self.segments.append(
                        (np.concatenate([obs[i, t:end], nxt[i, end - 1 : end]]), act[i, t:end])
                    )
                    self.rows += end - t
                t = end
        while self.segments and self.rows - len(self.segments[0][1]) >= 2 * int(self.cfg.t_pre):
            self.rows -= len(self.segments.popleft()[1])

    def score(self, obs, act, next_obs, is_init) -> np.ndarray:
        """κ ``[N, T]`` of a batch, streamed step by step (each env's feature history restarts at
        its episode starts and otherwise carries over from the previous batch)."""
        obs, act, nxt = (np.asarray(x, dtype=np.float64) for x in (obs, act, next_obs))
        is_init = np.asarray(is_init, dtype=bool)
        n, T = obs.shape[:2]
        out = np.zeros((n, T))
        if self.est is None:
            return out
        for t in range(T):
            for i in np.flatnonzero(is_init[:, t]):
                self.est.reset_env(int(i))
            out[:, t] = self.est.step(obs[:, t], act[:, t], nxt[:, t], np.ones(n, dtype=bool))[
                "kappa"
            ]
        return out

    def end_batch(self) -> None:
        self.batches += 1
        due = self.est is None or self.batches % self.refit_every == 0
        if due and self.rows >= int(self.cfg.t_pre):
            self._fit()

    def state_dict(self) -> dict[str, Any]:
        return {
            "est": None if self.est is None else self.est.state_dict(),
            "fits": self.fits,
            "batches": self.batches,
            "segments": [(torch.as_tensor(o), torch.as_tensor(a)) for o, a in self.segments],
            "rows": self.rows,
        }

    def load_state_dict(self, s: dict[str, Any]) -> None:
        from epistrap.kappa.registry import estimator_from_state_dict

        self.est = None if s["est"] is None else estimator_from_state_dict(s["est"])
        if self.est is not None:
            self.est.reset(self.n_envs)
        self.fits, self.batches, self.rows = int(s["fits"]), int(s["batches"]), int(s["rows"])
        self.segments = deque((o.numpy(), a.numpy()) for o, a in s["segments"])


def masked_standardise(x: torch.Tensor, valid: torch.Tensor | None) -> torch.Tensor:
    """(x − mean) / std over the valid entries (all when ``valid`` is None)."""
    if valid is None:
        return (x - x.mean()) / x.std(unbiased=False).clamp_min(1e-4)
    m = valid.reshape(x.shape).to(x.dtype)
    count = m.sum().clamp_min(1)
    mean = (x * m).sum() / count
    std = (((x - mean) ** 2 * m).sum() / count).sqrt().clamp_min(1e-4)
    return (x - mean) / std
