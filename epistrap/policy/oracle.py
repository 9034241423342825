"""The RMA teacher's upper bound (issue #21): a policy trained with ``agent.belief_teacher=true``
read the *true* θ's features (:mod:`epistrap.belief.teacher`) where a student reads the belief's.
``epistrap evaluate oracle_theta=true`` runs such a checkpoint with the same features, taken
from the evaluator's privileged channel: what the policy would do with a belief that were
exact. It is an evaluator-only reference, never an agent: its id carries ``+oracle_theta``,
and any other checkpoint or agent source with it is a one-line error.

The driver (and :func:`~epistrap.evaluation.lockstep.run_lockstep`) calls
:meth:`OracleRunner.see_privileged` with every row's last ``info["privileged"]`` before each
``act``; without that call (κ pre-training's nominal env) the features are nominal.
"""

from __future__ import annotations

import numpy as np

from epistrap.belief.teacher import TeacherFeatures
from epistrap.policy.runner import PolicyRunner

ORACLE_SUFFIX = "+oracle_theta"


class OracleRunner(PolicyRunner):
    """A :class:`~epistrap.policy.runner.PolicyRunner` whose belief columns are the true θ's."""

    def __init__(self, actor, n_envs: int, deterministic: bool = True, seeds=None):
        super().__init__(actor, n_envs, deterministic, seeds)
        self.teacher = TeacherFeatures(self.belief_name)
        self._rows: tuple[list, np.ndarray] | None = None

    def see_privileged(self, privileged: list[dict], first: np.ndarray) -> None:
        """Each row's ``info["privileged"]`` for the next ``act`` (``first``: row at a reset)."""
        if len(privileged) != self.n:
            raise ValueError(f"{len(privileged)} privileged rows for {self.n} envs")
        self._rows = (list(privileged), np.asarray(first, dtype=bool))

    def _belief_features(self, obs: np.ndarray) -> np.ndarray:
        rows, self._rows = self._rows, None  # one step's θ, never reused for the next
        if rows is None:
            rows = ([{}] * self.n, np.ones(self.n, dtype=bool))
        return np.stack([self.teacher(p, bool(f)) for p, f in zip(*rows, strict=True)])
