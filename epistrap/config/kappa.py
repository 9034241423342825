"""Schema of the kappa group (:mod:`epistrap.kappa`)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class KappaConfig:
    """Compound Uncertainty Coefficient estimator (paper Sec. 2.2, Eqs. MSE_ensemble..sigma_s)."""

    #: none | ensemble (frozen, paper) | dual_ensemble (frozen + online, paper Sec. 5.1)
    name: str = "none"
    #: ensemble size M
    members: int = 5
    #: hidden width of each two-layer MLP member
    hidden: int = 64
    #: baseline (C1) transitions collected for pre-training, T_pre
    t_pre: int = 300
    #: z-score clip ceiling C
    clip_c: float = 5.0
    #: delay scaling coefficient c_tau
    c_tau: float = 0.3
    #: what σ_θ standardises (kappa/estimator.py::per_dim_score): paper (squared error, the
    #: default) | nll (Gaussian NLL of Δo under mean/log-variance members trained with NLL: noise
    #: the members predict is not surprise) | epistemic (member disagreement, MaxInfoRL's IG)
    sigma_theta: str = "paper"
    #: dims entering MSE_t: observed (masked dims excluded) | all (paper's literal formula)
    mse_dims: str = "observed"
    #: how mu0/sigma0 are measured on the buffer: oob (out-of-bag members, default) | in_bag
    #: (literal) | holdout (members fit the first 1 - holdout_frac of the buffer, mu0/sigma0 come
    #: from the rest, scored by every member: an honest floor for the epistemic variant too)
    noise_floor: str = "oob"
    holdout_frac: float = 0.3
    #: how σ_θ's z-score is formed from the buffer's scores: moments (mean / std, Eq. sigma_theta,
    #: the default) | robust (median / 1.4826·MAD: heavy-tailed scores such as the NLL's)
    standardise: str = "moments"
    epochs: int = 300
    lr: float = 1e-3
    weight_decay: float = 1e-5
    batch_size: int = 64
    #: dual_ensemble only: online ensemble learning rate and gradient steps per update
    online_lr: float = 1e-3
    online_steps: int = 1
    online_buffer: int = 2000
    #: dual_ensemble only: probability that a transition enters member m's bootstrap
    #: (Bernoulli mask)
    online_mask_prob: float = 0.5
    seed: int = 0
    #: where σ_s's masked set |M_t| and delay τ_t come from (Eq. sigma_s): told (the stressor
    #: description, the paper's reading) | measured (the belief's sensor and delay heads: needs
    #: belief=..., epistrap.belief.metrics.measured_sigma_s_inputs)
    sigma_s: str = "told"
    #: where σ_θ comes from: ensemble (the ensemble's standardised error, Eq. sigma_theta) |
    #: belief (1 - P(nominal) of the belief: needs belief=...)
    sigma_theta_source: str = "ensemble"
