"""The Compound Uncertainty Coefficient κ (paper Sec. 2.2, App. A/B).

- ``ensemble``: M two-layer MLP dynamics predictors as one batched layer (bootstrapped, frozen).
- ``features``: ensemble inputs ``[o_t; acc_t; a_t]``, targets ``Δo_t``, streaming history.
- ``estimator``: σ_θ, σ_s, κ formulas and the batched :class:`KappaEstimator`.
- ``dual``: frozen + online ensembles with information gain (Sec. 5.1).
- ``registry``: estimators by name, with capability flags (no string matches elsewhere).
- ``calibrate``: τ_low / τ_high from κ samples (App. B).
- ``exact_mi``: exact I(s; θ | b) of a discrete joint belief (Eq. kappa_compound).

Measured, never learned by the agent: nothing here imports ``epistrap.policy`` or ``epistrap.rl``.
"""

from epistrap.kappa.calibrate import (
    calibrate_thresholds,
    grid_above,
    kappa_by_condition_from_trace,
    post_onset_table,
)
from epistrap.kappa.dual import DualEnsembleEstimator
from epistrap.kappa.ensemble import BatchedEnsemble
from epistrap.kappa.estimator import (
    KappaEstimator,
    as_kappa_config,
    kappa,
    make_estimator,
    sigma_s,
    sigma_theta,
    validate_kappa_config,
)
from epistrap.kappa.exact_mi import entropies, entropy, mutual_information
from epistrap.kappa.features import FeatureHistory, acceleration, buffer_features, episode_features
from epistrap.kappa.registry import ESTIMATORS, estimator_from_state_dict, register_estimator

__all__ = [
    "BatchedEnsemble",
    "DualEnsembleEstimator",
    "ESTIMATORS",
    "estimator_from_state_dict",
    "register_estimator",
    "FeatureHistory",
    "KappaEstimator",
    "acceleration",
    "as_kappa_config",
    "buffer_features",
    "calibrate_thresholds",
    "entropies",
    "entropy",
    "episode_features",
    "grid_above",
    "kappa",
    "kappa_by_condition_from_trace",
    "make_estimator",
    "mutual_information",
    "post_onset_table",
    "sigma_s",
    "sigma_theta",
    "validate_kappa_config",
]
