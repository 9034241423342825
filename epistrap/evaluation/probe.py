"""Dynamics Information-Seeking detected from behaviour, for any agent (paper Sec. 5.4, last
paragraph): does the agent, once the dynamics may have changed, choose actions that carry more
information about them than its nominal actions did?

At every step the online ensemble of a ``kappa=dual`` estimator scores the expected information
gain (Sec. 5.1's disagreement about Δo) of the action the agent executed and of K reference
actions drawn around it at the same state (Gaussian, std ``probe_noise``, clipped to the action
box; ``probe_noise <= 0``: uniform over the box), all before the ensemble learns from the step's
outcome. The executed action's *rank* among them (0.5 = no preference, 1 = more informative than
every reference) controls for the state and the agent's gait; an agent that probes has
``probe_rank_post`` above ``probe_rank_pre``, and its post-onset information gain above the
paired C1 episode's (the leaderboard reports both). Without an estimator that gives an
information gain the columns are NaN.
"""

from __future__ import annotations

import numpy as np


class ProbeScorer:
    """``rank(obs, act, stepped) -> [N]``: the executed action's IG rank among K references."""

    def __init__(self, kappa, k: int, noise: float, low, high, seed: int):
        self.kappa, self.k, self.noise = kappa, int(k), float(noise)
        self.low, self.high = np.asarray(low, np.float64), np.asarray(high, np.float64)
        self.rng = np.random.default_rng([int(seed), 0x9E0B])

    def references(self, act: np.ndarray) -> np.ndarray:
        """``[K, N, a]`` reference actions at this step."""
        shape = (self.k, *act.shape)
        if self.noise <= 0:
            return self.rng.uniform(self.low, self.high, size=shape)
        ref = act[None] + self.noise * self.rng.standard_normal(shape)
        return np.clip(ref, self.low, self.high)

    def rank(self, obs: np.ndarray, act: np.ndarray, stepped: np.ndarray) -> np.ndarray:
        taken = self.kappa.candidate_info_gain(obs, act)
        ref = np.stack([self.kappa.candidate_info_gain(obs, r) for r in self.references(act)])
        rank = (ref < taken[None]).mean(0) + 0.5 * (ref == taken[None]).mean(0)
        return np.where(stepped, rank, np.nan)


class ThetaInformation:
    """The probe's instrument with ``probe_source=theta``: the expected information about θ
    (:func:`epistrap.belief.predictive.expected_information`) of an action at this step, under
    the belief's posterior (θ samples drawn once per step, shared by every action scored) and the
    agent's executed action history; the same ``candidate_info_gain(obs, act)`` as the
    ensemble's."""

    def __init__(self, model, max_delay: int, n: int, act_dim: int, samples: int, seed: int):
        from epistrap.belief.predictive import ActionHistory

        self.model, self.max_delay, self.m = model, int(max_delay), int(samples)
        self.rng = np.random.default_rng([int(seed), 0x7E7A])
        self.history = ActionHistory(n, act_dim)
        self.theta = self.visible = None

    def observe(self, post) -> None:
        from epistrap.belief.predictive import sample_theta

        self.theta, self.visible = sample_theta(post, self.m, self.rng), 1.0 - post.p_hidden

    def candidate_info_gain(self, obs, act) -> np.ndarray:
        from epistrap.belief.predictive import expected_information

        return expected_information(self.model, obs, self.history.lags(act), self.theta,
                                    self.visible, self.max_delay)  # fmt: skip

    def record(self, act) -> None:
        self.history.record(act)
