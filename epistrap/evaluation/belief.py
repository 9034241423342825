"""The belief over θ in the evaluator (#20; paper Sec. 5.1): a component that streams the
belief beside the agent (the agent never sees it), and the metric that scores it against the
privileged θ (evaluator-only). ``belief=none`` (the default) leaves both out.

Per episode (``episodes.csv``, :data:`BELIEF_EPISODE_COLUMNS`): the epistemic gap of the
belief's mean θ in the probe's units (windows of steps since onset, θ ranges over the whole
batch, as :mod:`epistrap.analysis.probe`), the mean −log q(θ_true) and 90 % credible-interval
coverage after onset, the true dynamics kind, the most probable kind 50 steps after onset and
at the end, and the time from onset until the most probable kind is the true one and stays so.
Per step (``trace.csv``): :func:`epistrap.belief.metrics.summary_columns`."""

from __future__ import annotations

import numpy as np

from epistrap.evaluation.metrics import Metric
from epistrap.evaluation.step import StepData

#: the episodes.csv columns of :class:`BeliefMetric` (only when a belief runs)
BELIEF_EPISODE_COLUMNS = (
    "belief_gap_0_50", "belief_gap_50_200", "belief_gap_200_end", "belief_neg_log_q",
    "belief_coverage90", "belief_true_kind", "belief_kind_at_50", "belief_kind_final",
    "belief_time_to_identify",
)  # fmt: skip
IDENTIFY_AT = 50  # steps after onset at which the kind attribution is read


class BeliefTracker:
    """Streams a :class:`epistrap.belief.Belief` over the batch: reads o_t and the action the
    agent sent at t − 1 (zeros at t = 0), nothing privileged."""

    def __init__(self, belief, n: int, act_dim: int):
        from epistrap.belief.targets import theta_vector

        self.belief, self.theta_vector = belief, theta_vector
        self.belief.reset(n)
        self.prev_action = np.zeros((n, act_dim), dtype=np.float32)

    @property
    def spec(self):
        return self.belief.spec

    def observe(self, obs: np.ndarray):
        """q_t(θ) from o_t and the action sent at t − 1 (before the agent's action at t)."""
        return self.belief.step(obs, self.prev_action)

    def record(self, act: np.ndarray) -> None:
        self.prev_action = np.asarray(act, dtype=np.float32)

    def step(self, obs: np.ndarray, act: np.ndarray):
        post = self.observe(obs)
        self.record(act)
        return post

    def theta_rows(self, theta: dict[int, dict], n: int) -> np.ndarray:
        """θ ``[n, K]`` in the belief's units from the privileged dicts (missing = nominal)."""
        return np.stack([self.theta_vector(theta.get(i, {}), self.spec) for i in range(n)])


class BeliefMetric(Metric):
    """The belief's gap, likelihood, coverage and identification per episode."""

    columns = BELIEF_EPISODE_COLUMNS

    def __init__(self, batch, onset, tracker: BeliefTracker):
        super().__init__(batch, onset)
        self.tracker = tracker
        self.mean, self.true, self.where, self.kinds = [], [], [], []
        self.nlq, self.cov, self.count = np.zeros(self.n), np.zeros(self.n), np.zeros(self.n)
        self.gaps = np.full((self.n, 3), np.nan)

    def on_step(self, s: StepData) -> None:
        from epistrap.belief.metrics import credible_coverage, neg_log_q, theta_mean

        post = s.belief
        if post is None:
            return
        theta = self.tracker.theta_rows(s.theta, self.n)
        alive = np.flatnonzero(s.stepped)
        self.mean.append(theta_mean(post)[alive])
        self.true.append(theta[alive])
        self.where.append(np.stack([alive, np.full(len(alive), s.t)], 1))
        self.kinds.append(np.where(s.stepped, post.kind, ""))
        p = s.post
        self.nlq[p] += neg_log_q(post, theta)[p]
        self.cov[p] += credible_coverage(post, theta, 0.9)[p]
        self.count[p] += 1

    def finish(self) -> None:
        from epistrap.analysis.probe import window_gaps
        from epistrap.belief.metrics import theta_ranges

        if not self.mean:
            return
        mean, true = np.concatenate(self.mean), np.concatenate(self.true)
        where = np.concatenate(self.where)
        rng = theta_ranges(true)
        keep = rng > 1e-12
        if keep.any():
            gap = (((mean[:, keep] - true[:, keep]) / rng[keep]) ** 2).mean(1)
            since = where[:, 1] - self.onset
            for i in range(self.n):
                m = where[:, 0] == i
                self.gaps[i] = list(window_gaps(gap[m], since[m]).values())
        self._true_kind = self._kind_of_episode(true, where)

    def _kind_of_episode(self, true: np.ndarray, where: np.ndarray) -> list[str]:
        """The dynamics kind in force after onset (its last step's θ), per env."""
        from epistrap.belief.targets import kind_index

        spec, out = self.tracker.spec, []
        for i in range(self.n):
            rows = true[where[:, 0] == i]
            out.append(spec.dyn_kinds[int(kind_index(rows[-1], spec))] if len(rows) else "")
        return out

    def row(self, i: int) -> dict:
        from epistrap.belief.metrics import time_to_identify

        kinds = [k[i] for k in self.kinds]
        true = self._true_kind[i] if self.mean else ""
        at = self.onset + IDENTIFY_AT
        alive_kinds = [k for k in kinds if k]
        tti = np.nan
        if true and len(alive_kinds) > self.onset:
            tti = time_to_identify(np.asarray(alive_kinds, dtype=object), true, self.onset,
                                   known=self.tracker.spec.dyn_kinds)  # fmt: skip
        c = self.count[i]
        return {
            "belief_gap_0_50": self.gaps[i, 0],
            "belief_gap_50_200": self.gaps[i, 1],
            "belief_gap_200_end": self.gaps[i, 2],
            "belief_neg_log_q": self.nlq[i] / c if c else np.nan,
            "belief_coverage90": self.cov[i] / c if c else np.nan,
            "belief_true_kind": true,
            "belief_kind_at_50": kinds[at] if at < len(kinds) and kinds[at] else "",
            "belief_kind_final": alive_kinds[-1] if alive_kinds else "",
            "belief_time_to_identify": tti,
        }
