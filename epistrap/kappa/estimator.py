"""The κ proxy of paper Sec. 2.2: κ = σ_θ + σ_s (Eq. kappa_approx), batched over N envs.

:class:`KappaEstimator` owns the frozen bootstrapped ensemble (``ensemble.py``) and the
streaming features (``features.py``) and applies the formulas of ``formulas.py`` (re-exported
here, with the config checks of ``validate.py``).

MSE units and dims (documented choice). ``MSE_t`` (Eq. MSE_ensemble) is computed as
``(1/M) Σ_m Σ_{j ∈ selected} ((f_m,j − Δo_j) / s_j)²`` with ``s_j`` the pre-training std of Δo_j,
i.e. a sum over the selected dims in *normalised* target units, so that every dim weighs alike
whatever its physical scale. ``mse_dims="all"`` selects every dim (the paper's literal formula;
with an identity normaliser, s_j = 1, it is exactly Eq. MSE_ensemble). ``mse_dims="observed"``
(default) drops the dims masked by an active observation stressor: their Δo is 0 by construction
and PO is already counted by σ_s. To keep the z-score of Eq. sigma_theta unbiased when dims are
dropped, μ0 and σ0 are those of the *same selection* over the pre-training buffer: we store the
per-dim mean e̅ and covariance Σ of the per-transition per-dim errors, so μ0(sel) = 1ᵀ_sel e̅ and
σ0(sel)² = 1ᵀ_sel Σ 1_sel, which equal the scalar μ0, σ0 when every dim is selected.

Noise floor (documented choice, ``kappa.noise_floor``). The paper records μ0, σ0 "over the
pre-training buffer". Scored with the members that trained on them (``in_bag``, the literal
reading), those transitions look easier than any new nominal transition, so σ_θ is biased
upward on fresh C1 data. ``oob`` (default) scores each buffer transition only with the members
whose bootstrap resample left it out (out-of-bag, ~37 % of members each): the same buffer, an
honest estimate of the nominal error, so that σ_θ ≈ 0 on nominal data as the paper intends.
``holdout`` fits the members on the first ``1 − holdout_frac`` of the buffer and measures μ0, σ0
on the rest with every member — the only honest floor for ``sigma_theta=epistemic``, whose
disagreement needs all members (so ``oob`` cannot apply to it).

Standardisation (``kappa.standardise``). ``moments`` (default) is Eq. sigma_theta's mean/std.
``robust`` uses the median and 1.4826·MAD of the same buffer scores (per selection of dims):
a few heavy-tailed buffer scores (the NLL's, on transitions the members fit badly) inflate σ0
and silence σ_θ under ``moments``; median/MAD ignore them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import torch

from epistrap.kappa.ensemble import BatchedEnsemble
from epistrap.kappa.features import FeatureHistory, buffer_features
from epistrap.kappa.formulas import (  # noqa: F401 (re-exported: the estimator's vocabulary)
    _EPS,
    MAD_TO_SD,
    MSE_DIMS,
    NOISE_FLOORS,
    SIGMA_THETA_VARIANTS,
    STANDARDISE,
    kappa,
    per_dim_score,
    sigma_s,
    sigma_theta,
)
from epistrap.kappa.registry import (
    estimator_class,
    estimator_from_state_dict,
    register_estimator,
)
from epistrap.kappa.validate import as_kappa_config, validate_kappa_config  # noqa: F401
from epistrap.utils import EpistrapError


# ------------------------------------------------------------------------ estimator
@register_estimator
class KappaEstimator:
    """Frozen bootstrapped ensemble -> σ_θ; stressor description -> σ_s; κ = σ_θ + σ_s.

    Usage: ``pretrain`` on C1 episodes, ``reset(n_envs)``, then ``step`` once per env step (and
    ``reset_env(i)`` whenever env i starts a new episode).
    """

    kind = "ensemble"
    has_online_part = False  # frozen: one copy serves every condition of an evaluation
    gives_info_gain = False

    def __init__(self, cfg: Any, obs_dim: int, act_dim: int):
        self.cfg = validate_kappa_config(cfg)
        self.obs_dim, self.act_dim = int(obs_dim), int(act_dim)
        self.in_dim = 2 * self.obs_dim + self.act_dim
        self.ensemble = BatchedEnsemble(
            self.in_dim,
            self.obs_dim,
            self.cfg.members,
            self.cfg.hidden,
            self.cfg.seed,
            probabilistic=self.cfg.sigma_theta != "paper",
        )
        self.mu0: float | None = None
        self.sigma0: float | None = None
        self.err_mean = np.zeros(self.obs_dim)  # e̅: per-dim baseline error (module doc)
        self.err_cov = np.zeros((self.obs_dim, self.obs_dim))  # Σ of per-dim errors
        self.ale_var = np.ones(self.obs_dim)  # per-dim baseline residual variance (normalised)
        self.err_buffer = np.zeros(
            (0, self.obs_dim)
        )  # per-transition per-dim buffer scores (robust)
        self._robust_cache: dict[bytes, tuple] = {}
        self.history: FeatureHistory | None = None

    @property
    def pretrained(self) -> bool:
        return self.mu0 is not None

    # ----------------------------------------------------------------- pre-training
    def pretrain(
        self, obs_episodes: Sequence[np.ndarray], act_episodes: Sequence[np.ndarray]
    ) -> dict[str, float]:
        """Fit on the first ``t_pre`` baseline (C1) transitions, freeze, record μ0, σ0 (App. B
        step 1). ``obs_episodes[i]`` is ``[T_i+1, obs_dim]``, ``act_episodes[i]``
        ``[T_i, act_dim]``."""
        c = self.cfg
        x, y = buffer_features(obs_episodes, act_episodes, limit=c.t_pre)
        if len(x) < c.t_pre:
            raise EpistrapError(
                f"kappa pre-training needs t_pre={c.t_pre} baseline transitions, got {len(x)}"
            )
        if x.shape[1] != self.in_dim:
            raise EpistrapError(
                f"kappa pre-training data has feature width {x.shape[1]}, expected {self.in_dim}"
            )
        fit_x, fit_y, base_x, base_y = x, y, x, y
        if c.noise_floor == "holdout":  # the last rows (the latest episodes) are never fitted
            n_fit = len(x) - max(1, int(round(c.holdout_frac * len(x))))
            if n_fit < 1:
                raise EpistrapError(
                    f"kappa.holdout_frac={c.holdout_frac} leaves no transitions to fit of "
                    f"t_pre={c.t_pre}"
                )
            fit_x, fit_y, base_x, base_y = x[:n_fit], y[:n_fit], x[n_fit:], y[n_fit:]
        losses = self.ensemble.fit(
            fit_x, fit_y, c.epochs, c.lr, c.weight_decay, c.batch_size, c.seed
        )
        self.ensemble.freeze()
        err, resid = self._per_dim_errors(base_x, base_y, oob=c.noise_floor == "oob")
        self.err_mean = err.mean(0)
        self.err_cov = np.atleast_2d(np.cov(err, rowvar=False, bias=True))
        self.ale_var = np.maximum(resid.var(0), 1e-8)
        self.err_buffer, self._robust_cache = err, {}
        mse = err.sum(1)
        self.mu0, self.sigma0 = float(mse.mean()), float(mse.std())
        return {
            "mu0": self.mu0,
            "sigma0": self.sigma0,
            "n": int(len(x)),
            "n_baseline": int(len(base_x)),
            "final_loss": float(losses[-1]),
        }

    def _per_dim_errors(self, x, y, oob: bool = False):
        """Per-transition per-dim score (``per_dim_score`` of ``kappa.sigma_theta``) and
        ensemble-mean residual, normalised units. ``oob``: only members that did not train on
        the transition count (rows with no such member are dropped); the epistemic variant
        always uses every member (disagreement needs them all)."""
        mean, var = (
            t.double().numpy() for t in self.ensemble.predict_dist_normalised(x)
        )  # [M, B, d]
        yn = (
            self.ensemble.normalise_targets(torch.as_tensor(y, dtype=torch.float32))
            .double()
            .numpy()
        )
        m, b = mean.shape[:2]
        weights = np.full((m, b), 1.0 / m)
        keep = np.ones(b, dtype=bool)
        if (
            oob
            and self.ensemble.bootstrap_indices is not None
            and self.cfg.sigma_theta != "epistemic"
        ):
            out_of_bag = np.ones((m, b), dtype=bool)
            for k, idx in enumerate(self.ensemble.bootstrap_indices.numpy()):
                out_of_bag[k, idx] = False
            n_oob = out_of_bag.sum(0)
            keep = n_oob > 0
            weights = out_of_bag / np.maximum(n_oob, 1)
        w = weights[:, keep, None]
        score = per_dim_score(mean[:, keep], var[:, keep], yn[keep], self.cfg.sigma_theta, w)
        resid = (mean[:, keep] * w).sum(0) - yn[keep]
        return score, resid

    # ------------------------------------------------------------------- streaming
    def reset(self, n_envs: int) -> None:
        self.history = FeatureHistory(n_envs, self.obs_dim)

    def reset_env(self, i: int) -> None:
        """Env i starts a new episode (vector envs that autoreset, e.g. the adaptive agent's)."""
        self.history.reset_env(i)

    def masked_matrix(self, n: int, masked_dims) -> np.ndarray:
        """``[N, d]`` bool of masked dims: from one list for all envs, or given per env."""
        arr = np.asarray(masked_dims)
        if arr.dtype == bool and arr.ndim == 2:
            if arr.shape != (n, self.obs_dim):
                raise EpistrapError(
                    f"masked-dims matrix has shape {arr.shape}, expected {(n, self.obs_dim)}"
                )
            return arr
        bad = [j for j in masked_dims if not 0 <= int(j) < self.obs_dim]
        if bad:
            raise EpistrapError(f"masked dim {bad[0]} out of range for obs_dim={self.obs_dim}")
        out = np.zeros((n, self.obs_dim), dtype=bool)
        out[:, np.asarray(list(masked_dims), dtype=int)] = True
        return out

    def selection(self, n: int, active: np.ndarray, masked_dims) -> np.ndarray:
        """``[N, d]`` bool: dims entering MSE_t (``observed`` drops masked dims where active)."""
        masked = self.masked_matrix(n, masked_dims)
        if self.cfg.mse_dims == "observed":
            return ~(masked & active[:, None])
        return np.ones((n, self.obs_dim), dtype=bool)

    def step(
        self,
        obs,
        action,
        next_obs,
        active,
        masked_dims: Sequence[int] = (),
        delay_steps: int = 0,
        po=None,
        mask_active=None,
    ) -> dict[str, np.ndarray]:
        """One transition per env (arrays ``[N, ·]``) -> dict of ``[N]`` arrays ``sigma_theta,
        sigma_s, kappa, mse``. ``active`` [N] marks envs past onset; ``masked_dims`` and
        ``delay_steps`` describe the stressor in force there: one list / int for all envs, or per
        env (``masked_dims`` a bool ``[N, d]`` matrix, ``delay_steps`` an ``[N]`` array), so envs
        of several conditions share one batched call. PO = (#masked dims)/obs_dim unless ``po``
        (scalar or [N]) overrides it (e.g. a drop probability). ``mask_active`` [N] (default
        ``active``) says where masked dims leave MSE_t: from the transition whose *next*
        observation is masked, i.e. one step before the stressor's onset step."""
        if not self.pretrained:
            raise EpistrapError("kappa estimator used before pretrain() or load_state_dict()")
        obs = np.asarray(obs, dtype=np.float64).reshape(-1, self.obs_dim)
        next_obs = np.asarray(next_obs, dtype=np.float64).reshape(-1, self.obs_dim)
        n = obs.shape[0]
        if self.history is None:
            self.reset(n)
        if self.history.n_envs != n:
            raise EpistrapError(
                f"kappa estimator was reset for {self.history.n_envs} envs, got {n}"
            )
        active = np.broadcast_to(np.asarray(active, dtype=bool), (n,))
        inputs = self.history.features(obs, np.asarray(action, dtype=np.float64).reshape(n, -1))
        x = torch.as_tensor(inputs, dtype=torch.float32)
        yn = self.ensemble.normalise_targets(torch.as_tensor(next_obs - obs, dtype=torch.float32))
        mask_active = (
            active
            if mask_active is None
            else np.broadcast_to(np.asarray(mask_active, dtype=bool), (n,))
        )
        masked = self.masked_matrix(n, masked_dims)  # once per step: selection and PO both use it
        sel = self.selection(n, mask_active, masked)
        out = self._score(x, yn, sel, active, masked, delay_steps, po)
        self._after_step(x, yn, sel, active, out)
        return out

    def _score(self, x, yn, sel, active, masked_dims, delay_steps, po) -> dict[str, np.ndarray]:
        if self.cfg.sigma_theta == "paper":
            pred = self.ensemble.predict_normalised(x)
            err = ((pred - yn) ** 2).mean(0).double().numpy()  # [N, d], member mean
        else:
            mean, var = (t.double() for t in self.ensemble.predict_dist_normalised(x))
            err = per_dim_score(
                mean.numpy(), var.numpy(), yn.double().numpy(), self.cfg.sigma_theta
            )
        w = sel.astype(np.float64)
        mse = (err * w).sum(1)
        if self.cfg.standardise == "robust":
            mu0, sigma0 = self.robust_baseline(sel)
        else:
            mu0 = w @ self.err_mean  # μ0, σ0 of the same selection (module doc)
            sigma0 = np.sqrt(np.maximum(((w @ self.err_cov) * w).sum(1), 0.0))
        s_theta = sigma_theta(mse, mu0, sigma0, self.cfg.clip_c)
        ok = sigma0 > _EPS
        z_theta = (
            (mse - mu0) / np.where(ok, sigma0, 1.0) * ok
        )  # unclipped: the change-point baselines' stream
        if po is None:
            po = masked_dims.sum(1) / self.obs_dim  # masked_dims: the [N, d] matrix from step()
        s_s = sigma_s(
            np.broadcast_to(np.asarray(po, float), active.shape),
            np.broadcast_to(np.asarray(delay_steps, float), active.shape),
            self.cfg.c_tau,
            active,
        )
        s_theta, s_s = np.asarray(s_theta), np.asarray(s_s)
        return {
            "sigma_theta": s_theta,
            "sigma_s": s_s,
            "kappa": kappa(s_theta, s_s),
            "mse": mse,
            "z_theta": z_theta,
        }

    def robust_baseline(self, sel: np.ndarray) -> tuple:
        """``kappa.standardise=robust``: per env, the median and 1.4826·MAD of the buffer's
        scores summed over that env's selected dims (``[N]`` each; cached per selection)."""
        if len(self.err_buffer) == 0:
            raise EpistrapError(
                "kappa.standardise=robust needs the buffer scores of pre-training "
                "(this state was saved without them: pre-train again)"
            )
        mu0, sigma0 = np.empty(len(sel)), np.empty(len(sel))
        for i, row in enumerate(sel):
            key = row.tobytes()
            if key not in self._robust_cache:
                scores = self.err_buffer[:, row].sum(1)
                med = float(np.median(scores))
                self._robust_cache[key] = (med, MAD_TO_SD * float(np.median(np.abs(scores - med))))
            mu0[i], sigma0[i] = self._robust_cache[key]
        return mu0, sigma0

    def _after_step(self, x, yn, sel, active, out) -> None:
        """Hook for the dual ensemble's online update; the frozen estimator learns nothing."""

    # ----------------------------------------------------------------- persistence
    def state_dict(self) -> dict[str, Any]:
        """Everything needed to rebuild (tensors and plain Python only: loads with weights_only)."""
        return {
            "kind": self.kind,
            "version": 1,
            "config": dataclasses.asdict(self.cfg),
            "obs_dim": self.obs_dim,
            "act_dim": self.act_dim,
            "ensemble": {k: v.clone() for k, v in self.ensemble.state_dict().items()},
            "mu0": self.mu0,
            "sigma0": self.sigma0,
            "err_mean": torch.as_tensor(self.err_mean),
            "err_cov": torch.as_tensor(self.err_cov),
            "ale_var": torch.as_tensor(self.ale_var),
            "err_buffer": torch.as_tensor(self.err_buffer),
        }

    def load_state_dict(self, sd: Mapping[str, Any]) -> None:
        if sd.get("obs_dim") != self.obs_dim or sd.get("act_dim") != self.act_dim:
            raise EpistrapError(
                f"kappa state is for obs_dim={sd.get('obs_dim')}, act_dim={sd.get('act_dim')}; "
                f"this estimator has {self.obs_dim}, {self.act_dim}"
            )
        self.ensemble.load_state_dict(sd["ensemble"])
        self.ensemble.freeze()
        self.mu0, self.sigma0 = sd["mu0"], sd["sigma0"]
        self.err_mean = np.asarray(sd["err_mean"], dtype=np.float64)
        self.err_cov = np.asarray(sd["err_cov"], dtype=np.float64)
        self.ale_var = np.asarray(sd["ale_var"], dtype=np.float64)
        # states saved before kappa.standardise existed carry no buffer scores (moments only)
        self.err_buffer = np.asarray(
            sd.get("err_buffer", np.zeros((0, self.obs_dim))), dtype=np.float64
        )
        self._robust_cache = {}

    @classmethod
    def from_state_dict(cls, sd: Mapping[str, Any]) -> KappaEstimator:
        """Rebuild this class from ``state_dict()`` (any kind:
        ``registry.estimator_from_state_dict``)."""
        if cls is KappaEstimator and sd.get("kind", cls.kind) != cls.kind:
            return estimator_from_state_dict(sd)
        est = cls(as_kappa_config(sd["config"]), sd["obs_dim"], sd["act_dim"])
        est.load_state_dict(sd)
        return est

    def clone(self) -> KappaEstimator:
        """An independent copy in the same state (weights, baseline statistics)."""
        return type(self).from_state_dict(self.state_dict())

    def summary(self) -> dict[str, Any]:
        """Baseline statistics for ``summary.json`` (μ0, σ0 of every dim; under
        ``standardise=robust`` the z-score uses the median/MAD of the selection instead)."""
        return {"mu0": self.mu0, "sigma0": self.sigma0, "standardise": self.cfg.standardise}


def make_estimator(cfg: Any, obs_dim: int, act_dim: int):
    """``kappa.name`` -> a fresh registered estimator (``none`` -> None); config validated first."""
    cfg = validate_kappa_config(cfg)
    return None if cfg.name == "none" else estimator_class(cfg.name)(cfg, obs_dim, act_dim)
