"""An amortised, factorised belief over θ (issue #20; paper Sec. 5.1–5.3; docs/belief.md).

A GRU over (o_t, a_{t−1}) whose output at every step is q_t(θ) for the θ in force at t,
factorised per perturbation kind of the registry (``spec.py``), trained by the NLL of its heads
(``heads.py``) on the privileged θ of episodes drawn from a randomize prior by a policy mixture
(``collect.py``, ``fit.py``, ``train.py``: ``epistrap train-belief``).

The evaluator's API: :class:`Belief` (``load``, ``reset``, ``step`` -> :class:`Posterior`) and
the pure functions of ``metrics.py`` re-exported here.
"""

from epistrap.belief.api import BELIEFS, Belief, load_belief
from epistrap.belief.features import INPUT_FIELDS
from epistrap.belief.metrics import (
    credible_coverage,
    epistemic_gap,
    measured_sigma_s_inputs,
    neg_log_q,
    sigma_theta_from_belief,
    summary_columns,
    theta_mean,
    theta_ranges,
    time_to_identify,
)
from epistrap.belief.posterior import Posterior, select, stack
from epistrap.belief.targets import theta_vector

__all__ = [
    "BELIEFS",
    "Belief",
    "INPUT_FIELDS",
    "Posterior",
    "credible_coverage",
    "epistemic_gap",
    "load_belief",
    "measured_sigma_s_inputs",
    "neg_log_q",
    "select",
    "sigma_theta_from_belief",
    "stack",
    "summary_columns",
    "theta_mean",
    "theta_ranges",
    "theta_vector",
    "time_to_identify",
]
