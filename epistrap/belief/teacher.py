"""RMA's phase 1 for the belief-conditioned agent (issue #21; Kumar et al. 2021): the policy
first trains on the *true* θ, written in exactly the format of
:func:`~epistrap.belief.conditioning.policy_features` (one-hot P(kind), the true scale with
std 0, the true delay, the true observation kind and hidden dims), then fine-tunes onto the
frozen belief's features (phase 2: same columns, ``agent.belief_teacher=false``), which are the
belief's estimate of the same numbers.

``agent.belief_teacher=true`` is training-only: the features come from the privileged channel,
so ``evaluate`` refuses a teacher checkpoint (:func:`epistrap.policy.load.load_policy`) unless
asked for the upper bound it gives, ``oracle_theta=true`` (the evaluator hands each row's
privileged dict to the runner, and ``+oracle_theta`` marks the agent id). The policy reads
:class:`TeacherFeatures` through the ``teacher_theta`` block of :mod:`epistrap.policy.inputs`,
after the previous action, where the belief's features go.
"""

from __future__ import annotations

import numpy as np

from epistrap.belief.conditioning import policy_features
from epistrap.belief.posterior import Posterior
from epistrap.belief.targets import kind_index, row_targets


def oracle_posterior(template: Posterior, spec, privileged: dict, first: bool) -> Posterior:
    """A one-row :class:`Posterior` that is certain of the true θ of this step (the targets the
    belief is fit to, :func:`epistrap.belief.targets.row_targets`), shaped like ``template`` (the
    belief's posterior at a reset): E[scale | kind] and its std of the kinds not in force stay
    the template's, as the belief reports them when it sees no evidence for a kind."""
    t = row_targets(privileged, spec, first)
    theta, kind = t["theta"], int(kind_index(t["theta"], spec))
    p_kind = np.zeros((1, len(spec.dyn_kinds)))
    p_kind[0, kind] = 1.0
    delay = np.zeros_like(template.delay_probs)
    if delay.shape[1] and spec.dyn_kinds[kind] == "action_delay":
        j = spec.components.index("action_delay")
        delay[0, int(np.clip(round(theta[j]), 1, delay.shape[1])) - 1] = 1.0
    p_obs = np.zeros_like(template.p_obs_kind)
    p_obs[0, min(int(t["obs_kind"]), p_obs.shape[1] - 1)] = 1.0
    post = Posterior(
        dyn_kinds=template.dyn_kinds,
        obs_kinds=template.obs_kinds,
        p_kind=p_kind,
        p_nominal=p_kind[:, 0].copy(),
        delay_probs=delay,
        p_obs_kind=p_obs,
        p_hidden=t["hidden"][None, : template.p_hidden.shape[1]].astype(np.float64),
    )
    for k in template.scale_mean:  # a kind not in force keeps the belief's no-evidence values
        true = spec.dyn_kinds[kind] == k
        post.scale_mean[k] = (
            np.array([theta[spec.components.index(k)]]) if true else template.scale_mean[k]
        )
        post.scale_std[k] = np.zeros(1) if true else template.scale_std[k]
    return post


class TeacherFeatures:
    """The true θ's policy features of one step, in the format of the belief ``belief_name``
    (its spec and its no-evidence posterior as the template)."""

    def __init__(self, belief_name: str, env_id: str | None = None):
        from epistrap.belief.conditioning import blank_posterior, load

        belief = load(belief_name, obs_dim=None, env_id=env_id)
        self.belief_spec, self.template = belief.spec, blank_posterior(belief)
        self.width = int(policy_features(self.template).shape[1])

    def __call__(self, privileged: dict | None, first: bool) -> np.ndarray:
        """``[F]`` from one env's ``info["privileged"]`` (``first``: at a reset: nominal)."""
        post = oracle_posterior(self.template, self.belief_spec, privileged or {}, first)
        return policy_features(post)[0]
