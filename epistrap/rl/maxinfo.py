"""MaxInfo-PPO (``agent=maxinfo_ppo``): the Adaptive Safety Architecture as a trainable agent (#10).

Paper Sec. 3 (MaxInfoRL objective, κ-adaptive safety budget), Table 1, Sec. 5.1 (dual ensemble).
PPO on the reward ``R_task + α(κ_t)·IG_t`` under the constraint ``E[R_risk,t − δ(κ_t)] ≤ 0``:

1. ``process_batch`` (before GAE), per batch of N envs × T steps:
   - κ_t: the paper's frozen ensemble streamed over the batch
     (:class:`~epistrap.rl.safety.TrainKappa`, re-fitted every
     ``maxinfo.kappa_refit_every`` batches on nominal transitions);
   - IG_t: MaxInfoRL's information gain of each transition under the online probabilistic
     ensemble *before* it learns from the batch, then standardised by its running mean/std
     (centred, so entering High is not rewarded by itself); then the ensemble learns the batch;
   - α(κ_t) by ``regime.alpha_schedule`` (linear / sigmoid ramp τ_low → τ_high, or ``auto``:
     κ-free, log α moved by ``alpha_lr`` towards realised IG = ``alpha_target`` × the first
     batch's IG); δ(κ_t) the per-step budget, ``δ_max`` in Low down to ``δ_min`` in High;
   - the task reward gets ``α·IG_norm`` added, then the usual return scaling;
   - λ: a PID-Lagrangian update every ``maxinfo.pid_every`` batches (10 × 2048 ≈ OmniSafe's
     20k-step epoch, so its CPPOPID gains keep their meaning) on cost = H·mean_t c_t vs budget =
     H·mean_t δ(κ_t) over those batches (H = ``maxinfo.cost_horizon``: per-episode units);
     none before ``maxinfo.constraint_warmup_frames`` (default 0), so λ stays at λ₀ while the
     agent first learns to move.
2. ``estimate_advantages``: the reward GAE, and a second GAE of the (return-scaled) cost over a
   cost critic (an MLP on the normalised observation); each advantage standardised over the
   valid steps, then ``A = (A_R − λ A_C) / (1 + λ)`` (no further standardisation in the loss).
3. ``extra_losses``: the cost critic's squared error. ``train_log.csv`` gets ``lambda``,
   ``cost``, ``cost_budget``, ``info_gain``, ``alpha``, ``kappa``, ``frac_high`` ...

The risk cost c_t comes from the privileged channel through the trainer-only ``cost`` info
(:mod:`epistrap.envs.risk`); the policy reads ``observation`` only. Dynamics Information-Seeking
is a run-time behaviour (``regime=adaptive`` in ``evaluate``), not used while collecting: PPO's
ratio needs the actions the policy itself sampled.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch
from omegaconf import DictConfig
from tensordict import TensorDictBase
from torch import nn
from torchrl.objectives.value.functional import generalized_advantage_estimate

from epistrap.policy.normalizers import RunningReturnScaler
from epistrap.regime import resolve_thresholds, schedules, select_regime
from epistrap.rl.safety import (
    InfoGainModel,
    PIDLagrangian,
    RunningMoments,
    TrainKappa,
    masked_standardise,
)
from epistrap.rl.trainer import PPOTrainer, register_trainer
from epistrap.utils import EpistrapError


def validate_maxinfo(cfg: DictConfig) -> None:
    """One-line errors for MaxInfo-PPO's own settings (regime values are checked by the regime)."""
    from epistrap.envs.risk import validate_risk

    m = cfg.agent.maxinfo
    for key in (
        "ig_members",
        "ig_hidden",
        "ig_steps",
        "ig_batch",
        "ig_buffer",
        "kappa_refit_every",
        "cost_horizon",
        "pid_d_delay",
        "pid_every",
        "kappa_t_pre",
        "kappa_epochs",
    ):
        if int(m[key]) < 1:
            raise EpistrapError(f"agent.maxinfo.{key}={m[key]}: must be >= 1")
    for key in (
        "pid_kp",
        "pid_ki",
        "pid_kd",
        "lambda_init",
        "lambda_max",
        "cost_critic_coeff",
        "constraint_warmup_frames",
    ):
        if float(m[key]) < 0:
            raise EpistrapError(f"agent.maxinfo.{key}={m[key]}: must be >= 0")
    if not 0 <= float(m.pid_ema) < 1:
        raise EpistrapError(f"agent.maxinfo.pid_ema={m.pid_ema}: expected a value in [0, 1)")
    if float(m.ig_lr) <= 0:
        raise EpistrapError(f"agent.maxinfo.ig_lr={m.ig_lr}: must be > 0")
    if cfg.kappa is not None and cfg.kappa.name not in ("none", "ensemble"):
        raise EpistrapError(
            f"kappa={cfg.kappa.name}: MaxInfo-PPO's training-time kappa is the frozen ensemble "
            "(kappa=ensemble or the default); its IG comes from its own online ensemble"
        )
    resolve_thresholds(cfg.regime, cfg.env)
    validate_risk(cfg.env.risk)


def training_kappa_config(cfg: DictConfig):
    """The κ config the trainer streams: ``kappa`` when set, else the paper's ensemble defaults;
    T_pre and epochs from ``agent.maxinfo.kappa_t_pre`` / ``kappa_epochs``."""
    import dataclasses

    from epistrap.config import KappaConfig
    from epistrap.kappa.estimator import as_kappa_config

    base = (
        KappaConfig(name="ensemble", seed=int(cfg.seed))
        if cfg.kappa is None or cfg.kappa.name == "none"
        else as_kappa_config(cfg.kappa)
    )
    m = cfg.agent.maxinfo
    return dataclasses.replace(base, t_pre=int(m.kappa_t_pre), epochs=int(m.kappa_epochs))


@register_trainer("maxinfo_ppo")
class MaxInfoPPOTrainer(PPOTrainer):
    """PPO-Lagrangian with a κ-weighted information-gain bonus (module doc)."""

    uses_risk_cost = True
    normalize_advantage = False  # estimate_advantages standardises both before mixing them

    def __init__(self, cfg: DictConfig, run_dir):
        validate_maxinfo(cfg)
        super().__init__(cfg, run_dir)
        m, n = self.a.maxinfo, int(self.a.num_envs)
        act_dim = int(self.action_spec.shape[-1])
        self.env_obs_dim = int(self.input_spec()["env_obs_dim"])  # κ reads the env's own obs
        self.tau_low, self.tau_high = resolve_thresholds(cfg.regime, cfg.env)
        self.kappa = TrainKappa(
            training_kappa_config(cfg), self.env_obs_dim, act_dim, n, int(m.kappa_refit_every)
        )
        self.ig = InfoGainModel(
            self.env_obs_dim,
            act_dim,
            m.ig_members,
            m.ig_hidden,
            m.ig_lr,
            m.ig_steps,
            m.ig_batch,
            m.ig_buffer,
            seed=self.seed,
        )
        self.ig_norm = RunningMoments()
        self.pid = PIDLagrangian(
            m.pid_kp, m.pid_ki, m.pid_kd, m.pid_d_delay, m.pid_ema, m.lambda_init, m.lambda_max
        )
        self.cost_scaler = RunningReturnScaler(self.a.gamma)
        self.log_alpha = math.log(max(float(cfg.regime.alpha_max), 1e-8))
        self.ig_ref: float | None = None  # auto α: the first batch's mean IG
        self.stats: dict[str, float] = {}
        self.pending: list[tuple] = []  # (cost, budget) of the batches since the last λ update

    # ------------------------------------------------------------------ builders
    def make_agent(self):
        agent = super().make_agent()
        cells = list(self.a.mlp_hidden)
        layers: list[nn.Module] = []
        width = self.obs_dim
        for c in cells:
            layers += [nn.Linear(width, c), nn.Tanh()]
            width = c
        self.cost_critic = nn.Sequential(*layers, nn.Linear(width, 1))
        return agent

    def parameters(self) -> list[torch.nn.Parameter]:
        return super().parameters() + list(self.cost_critic.parameters())

    def cost_value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.cost_critic(self.agent.obs_norm(obs))

    # --------------------------------------------------------------------- hooks
    def process_batch(self, batch: TensorDictBase) -> TensorDictBase:
        d = self.env_obs_dim
        obs, nxt = batch["observation"][..., :d], batch["next", "observation"][..., :d]
        act = batch["action"]
        is_init = batch["is_init"].squeeze(-1)
        cost = batch["next", "cost"].float().reshape(is_init.shape)
        nominal = batch["next", "nominal"].reshape(is_init.shape) > 0.5
        kappa = self.kappa.score(obs, act, nxt, is_init)
        self.kappa.add_nominal(obs, act, nxt, nominal, is_init)
        self.kappa.end_batch()
        info, budget = self._info_gain_bonus(batch, obs, act, nxt, kappa)
        mean_cost, mean_budget = float(cost.mean()), float(budget.mean())
        self._update_lagrangian(mean_cost, mean_budget)
        lam = self.pid.value
        batch = super().process_batch(batch)
        batch.set(
            ("next", "cost_scaled"), self.cost_scaler(cost.unsqueeze(-1), batch["next", "done"])
        )
        self.stats = self._batch_stats(batch, lam, mean_cost, mean_budget, info, kappa, nominal)
        return batch

    def _info_gain_bonus(self, batch, obs, act, nxt, kappa) -> tuple[dict[str, Any], Any]:
        """IG_t under the online ensemble *before* it learns this batch (the expected gain of
        its outcomes), then the ensemble learns it; α(κ_t) and the budget δ(κ_t); the task
        reward gets α·IG_norm added (not on the first batch: it only fits the model, no IG
        yet); ``auto`` α moves. Returns the logged IG quantities and δ(κ_t)."""
        r = self.cfg.regime
        scored = self.ig.fitted
        ig = self.ig.info_gain(obs, act)
        if scored:
            self.ig_norm.update(ig)
        ig_nll = self.ig.learn(obs, act, nxt)
        alpha, budget = schedules(kappa, self.tau_low, self.tau_high, r, math.exp(self.log_alpha))
        ig_n = self.ig_norm.normalise(ig)
        bonus = torch.as_tensor(alpha, dtype=torch.float32) * ig_n.float()
        if scored:
            batch["next", "reward"] = batch["next", "reward"] + bonus.unsqueeze(-1)
        else:
            bonus = torch.zeros_like(bonus)
        if r.alpha_schedule == "auto" and scored:
            self._step_auto_alpha(float(ig.mean()))
        return dict(ig=ig, ig_n=ig_n, ig_nll=ig_nll, alpha=alpha, bonus=bonus), budget

    def _step_auto_alpha(self, mean_ig: float) -> None:
        """``alpha_schedule=auto``: log α towards realised IG = ``alpha_target`` × the first
        scored batch's IG, capped at ``alpha_max``."""
        r = self.cfg.regime
        self.ig_ref = self.ig_ref or mean_ig
        step = float(r.alpha_lr) * (float(r.alpha_target) - mean_ig / max(self.ig_ref, 1e-12))
        self.log_alpha = min(self.log_alpha + step, math.log(max(float(r.alpha_max), 1e-8)))

    def _update_lagrangian(self, mean_cost: float, mean_budget: float) -> None:
        """Queue this batch's (cost, budget) once past the warm-up (before it λ stays at λ₀);
        every ``pid_every`` batches, one PID update on their means in per-episode units."""
        m = self.a.maxinfo
        if self.frames >= int(m.constraint_warmup_frames):
            self.pending.append((mean_cost, mean_budget))
        if len(self.pending) >= int(m.pid_every):  # OmniSafe updates λ once per epoch
            c, b = np.mean(self.pending, axis=0)
            horizon = int(m.cost_horizon)
            self.pid.update(horizon * c, horizon * b)
            self.pending = []

    def _batch_stats(self, batch, lam, mean_cost, mean_budget, info, kappa, nominal) -> dict:
        """The ``train_log.csv`` columns of this batch."""
        regime = np.asarray(select_regime(kappa, self.tau_low, self.tau_high))
        any_nominal = bool(nominal.any())
        nan = float("nan")
        return {
            "lambda": lam,
            "cost": mean_cost,
            "cost_budget": mean_budget,
            "cost_excess": int(self.a.maxinfo.cost_horizon) * (mean_cost - mean_budget),
            "falls": int(batch["next", "terminated"].sum()),
            "info_gain": float(info["ig"].mean()),
            "info_gain_norm": float(info["ig_n"].mean()),
            "ig_nll": info["ig_nll"],
            "alpha": float(np.mean(info["alpha"])),
            "bonus": float(info["bonus"].mean()),
            "kappa": float(kappa.mean()),
            "frac_high": float((regime == 2).mean()),
            "kappa_nominal": float(kappa[nominal.numpy()].mean()) if any_nominal else nan,
            "frac_high_nominal": (
                float((regime[nominal.numpy()] == 2).mean()) if any_nominal else nan
            ),
            "frac_transition": float((regime == 1).mean()),
            "kappa_fits": self.kappa.fits,
        }

    def estimate_advantages(self, batch: TensorDictBase) -> None:
        super().estimate_advantages(batch)
        valid = batch.get("shifted_valid", None)
        with torch.no_grad():
            v = self.cost_value(batch["observation"])
            v_next = self.cost_value(batch["next", "observation"])
            adv_c, target_c = generalized_advantage_estimate(
                self.a.gamma,
                self.a.lmbda,
                v,
                v_next,
                batch["next", "cost_scaled"],
                batch["next", "done"],
                batch["next", "terminated"],
                time_dim=batch.ndim - 1,
            )
        lam = self.pid.value
        adv_r = masked_standardise(batch["advantage"], valid)
        adv_c = masked_standardise(adv_c, valid)
        batch.set("advantage", (adv_r - lam * adv_c) / (1.0 + lam))
        batch.set("cost_target", target_c)
        if valid is not None:
            batch.set("cost_valid", valid.reshape(target_c.shape))

    def extra_losses(self, minibatch: TensorDictBase, loss_td) -> dict[str, torch.Tensor]:
        sq = (self.cost_value(minibatch["observation"]) - minibatch["cost_target"]).pow(2)
        valid = minibatch.get("cost_valid", None)
        if valid is not None:
            sq = torch.where(valid, sq, torch.zeros_like(sq)).sum() / valid.sum().clamp_min(1)
        return {"cost_critic": float(self.a.maxinfo.cost_critic_coeff) * sq.mean()}

    def on_iteration_end(self, batch: TensorDictBase, row: dict[str, Any]) -> None:
        row.update(self.stats)

    # ---------------------------------------------------------------- resume
    @staticmethod
    def evaluation_info(ckpt: dict) -> dict:
        """The trained λ (PID-Lagrangian, logged in trace.csv) and, under
        ``alpha_schedule=auto``, the tuned α the evaluator logs instead of α(κ)."""
        trained = ckpt.get("maxinfo", {})
        out = {"lambda": float(trained.get("pid", {}).get("value", float("nan")))}
        out["alpha_auto"] = (
            float(np.exp(trained["log_alpha"])) if "log_alpha" in trained else float("nan")
        )
        return out

    def state_dict(self) -> dict[str, Any]:
        sd = super().state_dict()
        sd["maxinfo"] = {
            "cost_critic": self.cost_critic.state_dict(),
            "pid": self.pid.state_dict(),
            "ig": self.ig.state_dict(),
            "ig_norm": self.ig_norm.state_dict(),
            "cost_scaler": self.cost_scaler.state_dict(),
            "kappa": self.kappa.state_dict(),
            "log_alpha": self.log_alpha,
            "ig_ref": self.ig_ref,
            "pending": [list(p) for p in self.pending],
        }
        return sd

    def load_state_dict(self, state: dict[str, Any], source: str = "checkpoint") -> None:
        super().load_state_dict(state, source)
        m = state.get("maxinfo")
        if m is None:
            raise EpistrapError(
                f"resume={source}: checkpoint has no MaxInfo-PPO state (written by another trainer)"
            )
        self.cost_critic.load_state_dict(m["cost_critic"])
        self.pid.load_state_dict(m["pid"])
        self.ig.load_state_dict(m["ig"])
        self.ig_norm.load_state_dict(m["ig_norm"])
        self.cost_scaler.load_state_dict(m["cost_scaler"])
        self.kappa.load_state_dict(m["kappa"])
        self.log_alpha, self.ig_ref = float(m["log_alpha"]), m["ig_ref"]
        self.pending = [tuple(p) for p in m.get("pending", [])]
