"""Schema of the regime group (:mod:`epistrap.regime`)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class RegimeConfig:
    """Regime selector (paper Table 1): Low kappa < tau_low <= Transition <= tau_high < High."""

    #: passive: regimes are computed and logged, not acted on | adaptive: at run time High ->
    #: Dynamics Information-Seeking in limp mode, Transition -> a milder DIS, Low -> the policy
    name: str = "passive"
    #: null = take the env's calibrated thresholds
    tau_low: float | None = None
    tau_high: float | None = None
    #: MaxInfoRL weight alpha(kappa) (MaxInfo-PPO's training reward): linear | sigmoid ramp
    #: from 0 at tau_low to alpha_max at tau_high, or auto (kappa-free, tuned to alpha_target)
    alpha_schedule: str = "linear"
    alpha_max: float = 1.0
    #: auto only: target mean normalised IG per step and the log-alpha step size
    alpha_target: float = 0.5
    alpha_lr: float = 0.05
    #: per-step safety budget delta(kappa) of E[R_risk - delta(kappa)] <= 0: delta_max in Low,
    #: delta_min in High, the same ramp in between (cost units of env.risk)
    delta_max: float = 0.2
    delta_min: float = 0.05
    #: adaptive only: K candidate actions (the policy's + K-1 Gaussian perturbations of std
    #: dis_noise) scored by the online ensemble's expected IG; High scales the chosen action by
    #: limp_scale; Transition uses noise dis_noise/2 and full scale
    dis_candidates: int = 8
    dis_noise: float = 0.3
    limp_scale: float = 0.8
    #: adaptive only: what scores the candidates: ensemble (the online ensemble's disagreement
    #: about Δo, Sec. 5.1) | theta (the information about θ of o_{t+1} under the belief: a
    #: θ-conditioned model over posterior samples; needs belief=; epistrap/regime/dis_theta.py)
    dis_score: str = "ensemble"
    #: adaptive only: when DIS acts: kappa (the previous step's regime outside Low) | belief (the
    #: belief is unsure of the dynamics kind, 1 - max P(kind) > dis_uncertainty; stops once sure)
    dis_trigger: str = "kappa"
    dis_uncertainty: float = 0.2
    #: dis_score=theta: θ samples per step, and the θ model (a shipped belief's name: its
    #: theta_model.pt, or a file from benchmarks/belief/theta_model.py)
    dis_theta_samples: int = 16
    theta_model: str = "walker2d"
    #: dis_score=theta: act only where the best candidate's expected information about θ exceeds
    #: that of the policy's own action by more than this (nats; the flag `dis` then marks only
    #: the replaced steps); 0 = always the best candidate (the first design)
    dis_min_gain: float = 0.0
