"""What the evaluation driver hands every metric after each step (:class:`StepData`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass
class KappaOut:
    """κ's outputs at one step, one value per env (NaN where no estimator ran): σ_θ, σ_s,
    κ = σ_θ + σ_s (paper Eq. 3), the online ensemble's info gain, σ_θ's z-score."""

    sigma_theta: np.ndarray
    sigma_s: np.ndarray
    kappa: np.ndarray
    info_gain: np.ndarray
    z_theta: np.ndarray

    @classmethod
    def empty(cls, n: int) -> KappaOut:
        return cls(*(np.full(n, np.nan) for _ in range(5)))


@dataclass
class StepData:
    """Step ``t`` of all envs in the batch. ``stepped``: envs that made this step (alive before
    it); ``post``: stepped and ``t >= onset``. ``memory``: the actor's recurrent state after
    reading ``obs`` (None for a memoryless actor); ``theta``: env index -> the privileged θ in
    force (evaluator-only channel, never shown to the agent)."""

    t: int
    onset: int
    stepped: np.ndarray
    post: np.ndarray
    obs: np.ndarray
    act: np.ndarray
    next_obs: np.ndarray
    reward: np.ndarray
    vx: np.ndarray
    cost: np.ndarray
    kappa: KappaOut
    regime: np.ndarray
    alpha: np.ndarray
    delta: np.ndarray
    dis: np.ndarray
    memory: np.ndarray | None = None
    theta: dict[int, dict] = field(default_factory=dict)
    #: the belief's posterior q_t(θ) (epistrap.belief.Posterior), None without belief=...
    belief: Any = None
    #: the executed action's information-gain rank among reference actions
    #: (epistrap.evaluation.probe), None without an estimator that gives an information gain
    probe_rank: np.ndarray | None = None


@dataclass
class HalfStep:
    """Step ``t`` of the batch up to κ (the driver's ``act_and_step``): what κ and the rest of
    the step read. ``env``: the :class:`~epistrap.evaluation.envbatch.EnvStep`."""

    t: int
    obs: np.ndarray
    stepped: np.ndarray
    act: np.ndarray
    dis: np.ndarray
    memory: np.ndarray | None
    probe: np.ndarray | None
    belief: Any
    env: Any
