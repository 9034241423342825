"""Dual-ensemble κ estimator (``kappa=dual_ensemble``, paper Sec. 5.1 "Limitations").

One *frozen* ensemble anchors the baseline prior and gives σ_θ exactly as
:class:`~epistrap.kappa.estimator.KappaEstimator` does; a second, *online* ensemble starts as a
copy of it and keeps learning from post-onset (probe) transitions, so its disagreement tracks
what is still unknown about the shifted dynamics and closes the information-seeking loop.

Information gain (the IG(θ) of Eqs. pi_DIS / MaxInfoRL, Gaussian form as in MaxInfoRL):
``IG = ½ Σ_j log(1 + σ²_epi,j / σ²_ale,j)`` with σ²_epi,j the online members' prediction variance
of dim j and σ²_ale,j the baseline residual variance of dim j recorded at pre-training (both in
normalised target units; the ratio is unit-free). The sum runs over the same dims as MSE_t
(``kappa.mse_dims``). IG is computed on the current input *before* the online update on its
outcome, i.e. it is the expected gain of observing that outcome.

Online learning: each post-onset transition enters a ring buffer of ``online_buffer`` rows with a
Bernoulli(``online_mask_prob``) bootstrap mask per member (Osband et al.'s online bootstrap);
after each ``step`` the online ensemble takes ``online_steps`` AdamW steps on a minibatch of
``batch_size`` buffer rows. ``reset(n_envs)`` restarts the online ensemble from the frozen one and
empties the buffer (a new deployment); ``reset_env(i)`` only restarts env i's feature history.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

import numpy as np
import torch

from epistrap.kappa.estimator import KappaEstimator
from epistrap.kappa.registry import register_estimator


@register_estimator
class DualEnsembleEstimator(KappaEstimator):
    """Frozen ensemble (σ_θ, κ) + online ensemble (``info_gain``). ``step`` adds ``info_gain``."""

    kind = "dual_ensemble"
    has_online_part = True
    gives_info_gain = True

    def __init__(self, cfg: Any, obs_dim: int, act_dim: int):
        super().__init__(cfg, obs_dim, act_dim)
        self.online = None
        self._gen = torch.Generator().manual_seed(int(self.cfg.seed) + 1)
        self._clear_buffer()

    # ------------------------------------------------------------------ online part
    def _clear_buffer(self) -> None:
        B, M = int(self.cfg.online_buffer), int(self.cfg.members)
        self.buf_x = torch.zeros(B, self.in_dim)
        self.buf_y = torch.zeros(B, self.obs_dim)
        self.buf_w = torch.zeros(B, self.obs_dim)  # selected dims (masked dims carry nothing)
        self.buf_mask = torch.zeros(B, M)
        self.buf_n = 0  # rows filled
        self.buf_pos = 0  # next row to overwrite

    def reset_online(self) -> None:
        """Online ensemble := copy of the frozen one; empty ring buffer; fresh optimiser."""
        self.online = copy.deepcopy(self.ensemble).unfreeze()
        self.opt = torch.optim.AdamW(
            self.online.parameters(), lr=self.cfg.online_lr, weight_decay=self.cfg.weight_decay
        )
        self._clear_buffer()

    def pretrain(self, obs_episodes, act_episodes) -> dict[str, float]:
        out = super().pretrain(obs_episodes, act_episodes)
        self.reset_online()
        return out

    def reset(self, n_envs: int) -> None:
        super().reset(n_envs)
        self.reset_online()

    def add_transitions(self, x: torch.Tensor, yn: torch.Tensor, w: torch.Tensor) -> None:
        """Append rows (normalised targets) to the ring buffer with fresh bootstrap masks, in one
        indexed write (the masks are drawn row by row from the same stream as before)."""
        B, n = self.buf_x.shape[0], x.shape[0]
        masks = (
            torch.rand(n, self.cfg.members, generator=self._gen) < self.cfg.online_mask_prob
        ).float()
        pos = (self.buf_pos + torch.arange(n)) % B
        keep = slice(max(0, n - B), n)  # more rows than the buffer holds: the last B win
        self.buf_x[pos[keep]], self.buf_y[pos[keep]], self.buf_w[pos[keep]] = (
            x[keep],
            yn[keep],
            w[keep],
        )
        self.buf_mask[pos[keep]] = masks[keep]
        self.buf_pos = int((self.buf_pos + n) % B)
        self.buf_n = min(self.buf_n + n, B)

    def update_online(self) -> float:
        """``online_steps`` AdamW steps on random buffer minibatches; returns the last loss."""
        if self.buf_n == 0:
            return float("nan")
        loss_value = float("nan")
        bs = min(int(self.cfg.batch_size), self.buf_n)
        for _ in range(int(self.cfg.online_steps)):
            rows = torch.randint(0, self.buf_n, (bs,), generator=self._gen)
            pred = self.online(self.online.normalise_inputs(self.buf_x[rows]))  # [M, b, d]
            sq = ((pred - self.buf_y[rows]) ** 2 * self.buf_w[rows]).sum(-1)  # [M, b]
            mask = self.buf_mask[rows].T  # [M, b]: member m trains only on its bootstrap rows
            loss = ((sq * mask).sum(1) / mask.sum(1).clamp_min(1.0)).sum()
            self.opt.zero_grad(set_to_none=True)
            loss.backward()
            self.opt.step()
            loss_value = loss.item()
        return loss_value

    @torch.no_grad()
    def info_gain(self, inputs, sel=None) -> np.ndarray:
        """IG per row of raw ensemble inputs ``[B, in]`` (see module doc); ``sel`` [B, d] bool."""
        pred = self.online.predict_normalised(inputs).double().numpy()  # [M, B, d]
        ratio = pred.var(0) / self.ale_var
        w = np.ones_like(ratio) if sel is None else np.asarray(sel, dtype=np.float64)
        return 0.5 * (np.log1p(ratio) * w).sum(1)

    def candidate_info_gain(self, obs, actions) -> np.ndarray:
        """IG of each env's candidate action from its current history (history unchanged): for
        Dynamics Information-Seeking, score several actions by calling this once per candidate."""
        return self.info_gain(self.history.peek(obs, actions))

    def _score(self, x, yn, sel, active, masked_dims, delay_steps, po) -> dict[str, np.ndarray]:
        out = super()._score(x, yn, sel, active, masked_dims, delay_steps, po)
        out["info_gain"] = self.info_gain(x, sel)  # before learning from this outcome
        return out

    def _after_step(self, x, yn, sel, active, out) -> None:
        if active.any():
            idx = torch.as_tensor(np.flatnonzero(active))
            self.add_transitions(x[idx], yn[idx], torch.as_tensor(sel[active], dtype=torch.float32))
        self.update_online()

    # ----------------------------------------------------------------- persistence
    def state_dict(self) -> dict[str, Any]:
        sd = super().state_dict()
        sd["online"] = {k: v.detach().clone() for k, v in self.online.state_dict().items()}
        return sd

    def load_state_dict(self, sd: Mapping[str, Any]) -> None:
        super().load_state_dict(sd)
        self.reset_online()
        if "online" in sd:  # optimiser state and ring buffer are not saved
            self.online.load_state_dict(sd["online"])
