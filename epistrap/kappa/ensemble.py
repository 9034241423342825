"""Bootstrapped ensemble of M two-layer MLP dynamics predictors as ONE batched layer.

Paper Sec. 2.2 ("Tractable Online Approximation"): M lightweight two-layer MLPs
f_m([o_t; acc_t], a_t) -> Δo_t, each trained on its own bootstrap resample of the T_pre baseline
transitions, then frozen; their errors give MSE_t (Eq. MSE_ensemble).

All members live in stacked tensors (``w1 [M, in, hidden]``, ``w2 [M, hidden, out]``) and are
evaluated with ``torch.baddbmm``: one kernel call per layer, no Python loop over members, and one
optimiser step trains all members at once. Adam(W) is element-wise, so the batched optimisation
is the same as M independent optimisations of the same per-member loss.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

#: a normaliser std below this is treated as a constant feature (std 1) so it cannot blow up
_STD_FLOOR = 1e-6


def _as_tensor(x) -> torch.Tensor:
    if torch.is_tensor(x):
        return x.to(torch.float32)
    return torch.as_tensor(np.asarray(x, dtype=np.float32))


def _safe_std(x: torch.Tensor) -> torch.Tensor:
    std = x.std(dim=0, unbiased=False)
    return torch.where(std < _STD_FLOOR, torch.ones_like(std), std)


class BatchedEnsemble(nn.Module):
    """M two-layer MLPs ``in -> hidden (SiLU) -> out`` evaluated as one batched layer.

    Inputs and targets are standardised with buffers fitted on the pre-training buffer
    (``fit_normalisers``); the members work in normalised units, ``predict`` returns target units.
    After ``fit``, ``bootstrap_indices`` ([M, N] long) holds the rows each member was trained on.
    """

    def __init__(
        self,
        in_dim: int,
        out_dim: int,
        members: int = 5,
        hidden: int = 64,
        seed: int = 0,
        probabilistic: bool = False,
    ):
        super().__init__()
        self.in_dim, self.out_dim, self.members, self.hidden = (
            int(in_dim),
            int(out_dim),
            int(members),
            int(hidden),
        )
        self.probabilistic = bool(probabilistic)
        g = torch.Generator().manual_seed(int(seed))

        def uniform(shape, fan_in):  # nn.Linear's default init, drawn per member
            bound = 1.0 / math.sqrt(fan_in)
            return nn.Parameter((torch.rand(shape, generator=g) * 2 - 1) * bound)

        M, H = self.members, self.hidden
        self.w1 = uniform((M, self.in_dim, H), self.in_dim)
        self.b1 = uniform((M, 1, H), self.in_dim)
        width = 2 * self.out_dim if self.probabilistic else self.out_dim  # [mean; log-variance]
        self.w2 = uniform((M, H, width), H)
        self.b2 = uniform((M, 1, width), H)
        if (
            self.probabilistic
        ):  # PETS / mbrl-lib GaussianMLP: learned soft bounds on the log-variance
            self.max_logvar = nn.Parameter(torch.full((M, 1, self.out_dim), 0.5))
            self.min_logvar = nn.Parameter(torch.full((M, 1, self.out_dim), -10.0))
        self.register_buffer("in_mean", torch.zeros(self.in_dim))
        self.register_buffer("in_std", torch.ones(self.in_dim))
        self.register_buffer("out_mean", torch.zeros(self.out_dim))
        self.register_buffer("out_std", torch.ones(self.out_dim))
        self.bootstrap_indices: torch.Tensor | None = None
        self.frozen = False

    # ----------------------------------------------------------------- normalisation
    def fit_normalisers(self, inputs, targets) -> None:
        x, y = _as_tensor(inputs), _as_tensor(targets)
        self.in_mean.copy_(x.mean(0))
        self.in_std.copy_(_safe_std(x))
        self.out_mean.copy_(y.mean(0))
        self.out_std.copy_(_safe_std(y))

    def normalise_inputs(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.in_mean) / self.in_std

    def normalise_targets(self, y: torch.Tensor) -> torch.Tensor:
        return (y - self.out_mean) / self.out_std

    def denormalise_targets(self, yn: torch.Tensor) -> torch.Tensor:
        return yn * self.out_std + self.out_mean

    # ----------------------------------------------------------------------- forward
    def forward_dist(self, xn: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        """Normalised inputs -> (means ``[M, B, out]``, log-variances ``[M, B, out]`` or None)."""
        if xn.dim() == 2:
            xn = xn.unsqueeze(0).expand(self.members, -1, -1)
        h = torch.nn.functional.silu(torch.baddbmm(self.b1, xn, self.w1))
        out = torch.baddbmm(self.b2, h, self.w2)
        if not self.probabilistic:
            return out, None
        mean, raw = out[..., : self.out_dim], out[..., self.out_dim :]
        logvar = self.max_logvar - torch.nn.functional.softplus(self.max_logvar - raw)
        return mean, self.min_logvar + torch.nn.functional.softplus(logvar - self.min_logvar)

    def forward(self, xn: torch.Tensor) -> torch.Tensor:
        """Normalised inputs ``[B, in]`` (shared by all members) or ``[M, B, in]`` (one batch per
        member) -> normalised predictions (means) ``[M, B, out]``."""
        return self.forward_dist(xn)[0]

    @torch.no_grad()
    def predict_dist_normalised(self, x) -> tuple[torch.Tensor, torch.Tensor]:
        """Raw inputs -> (means, variances) ``[M, B, out]`` in normalised target units (variance 1
        for a deterministic ensemble, which predicts none)."""
        mean, logvar = self.forward_dist(self.normalise_inputs(_as_tensor(x)))
        return mean, torch.ones_like(mean) if logvar is None else logvar.exp()

    @torch.no_grad()
    def predict_normalised(self, x) -> torch.Tensor:
        """Raw inputs ``[B, in]`` -> predictions ``[M, B, out]`` in normalised target units."""
        return self(self.normalise_inputs(_as_tensor(x)))

    @torch.no_grad()
    def predict(self, x) -> torch.Tensor:
        """Raw inputs ``[B, in]`` -> predictions ``[M, B, out]`` in target units (Δo)."""
        return self.denormalise_targets(self.predict_normalised(x))

    # -------------------------------------------------------------------------- fit
    def fit(
        self,
        inputs,
        targets,
        epochs: int = 300,
        lr: float = 1e-3,
        weight_decay: float = 1e-5,
        batch_size: int = 64,
        seed: int = 0,
    ) -> list[float]:
        """Fit the normalisers on the whole buffer, then train member m on its own bootstrap
        resample (N rows drawn with replacement) with minibatch AdamW, all members in one batched
        optimisation. Loss: normalised MSE, or Gaussian NLL for a probabilistic ensemble. Returns
        the mean training loss per epoch."""
        if self.frozen:
            raise RuntimeError("BatchedEnsemble is frozen; fit a fresh one")
        x, y = _as_tensor(inputs), _as_tensor(targets)
        n = x.shape[0]
        self.fit_normalisers(x, y)
        xn, yn = self.normalise_inputs(x), self.normalise_targets(y)
        g = torch.Generator().manual_seed(int(seed))
        M = self.members
        self.bootstrap_indices = torch.randint(0, n, (M, n), generator=g)
        opt = torch.optim.AdamW(self.parameters(), lr=lr, weight_decay=weight_decay)
        bs = max(1, min(int(batch_size), n))
        self.train()
        losses = []
        for _ in range(int(epochs)):
            # each member visits its own bootstrap sample in its own random order
            order = self.bootstrap_indices.gather(
                1, torch.argsort(torch.rand(M, n, generator=g), dim=1)
            )
            total = 0.0
            for start in range(0, n, bs):
                rows = order[:, start : start + bs]  # [M, b]
                pred, logvar = self.forward_dist(xn[rows])
                # per-member mean, summed: member m's gradient is that of its own loss
                if logvar is None:
                    loss = ((pred - yn[rows]) ** 2).mean(dim=(1, 2)).sum()
                else:  # Gaussian NLL (constant dropped) + PETS's pull on the log-variance bounds
                    nll = (
                        ((pred - yn[rows]) ** 2 * torch.exp(-logvar) + logvar)
                        .mean(dim=(1, 2))
                        .sum()
                    )
                    loss = (
                        nll + 0.01 * (self.max_logvar.sum() - self.min_logvar.sum()) / self.out_dim
                    )
                opt.zero_grad(set_to_none=True)
                loss.backward()
                opt.step()
                total += loss.item() * rows.shape[1]
            losses.append(total / (n * M))
        self.eval()
        return losses

    def freeze(self) -> BatchedEnsemble:
        """Stop all learning: requires_grad False and eval mode (paper: frozen after T_pre, since
        continued training would learn the shifted dynamics and mask the fault)."""
        for p in self.parameters():
            p.requires_grad_(False)
        self.eval()
        self.frozen = True
        return self

    def unfreeze(self) -> BatchedEnsemble:
        for p in self.parameters():
            p.requires_grad_(True)
        self.train()
        self.frozen = False
        return self
