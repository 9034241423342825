"""What a policy reads of the belief (issue #21; RMA's recipe, Kumar et al. 2021: the policy
conditioned on an estimate of the environment's parameters): :func:`policy_features`, a fixed
summary of the frozen belief's posterior q_t(θ). ``agent.belief_input=walker2d`` appends it to
the observation through :mod:`epistrap.policy.inputs` (the ``belief`` block, one implementation
for training and evaluation, stepped on o_t and the action sent at t − 1); nothing here reads
the privileged channel.
"""

from __future__ import annotations

import numpy as np

from epistrap.belief.posterior import Posterior


def policy_features(post: Posterior) -> np.ndarray:
    """``[N, F]`` float32: P(kind) per dynamics kind, per scale kind log E[scale | kind] and its
    std, E[τ_t] (steps), P(observation kind) and P(dim hidden) per observation dim."""
    cols = [post.p_kind]
    for k in post.scale_mean:
        cols += [np.log(np.maximum(post.scale_mean[k], 1e-6))[:, None], post.scale_std[k][:, None]]
    delay = np.zeros((post.n, 1))
    if "action_delay" in post.dyn_kinds and post.delay_probs.shape[1]:
        steps = np.arange(1, post.delay_probs.shape[1] + 1)
        delay[:, 0] = post.p_of("action_delay") * (post.delay_probs * steps).sum(1)
    cols += [delay, post.p_obs_kind, post.p_hidden]
    return np.concatenate(cols, axis=1).astype(np.float32)


def load(name: str, obs_dim: int, env_id: str | None = None):
    from epistrap.belief.api import Belief

    return Belief.load(name, obs_dim=obs_dim, env_id=env_id)


def blank_posterior(belief) -> Posterior:
    """The belief's posterior after one step on zeros, on a fresh one-env batch: its columns and
    the values it reports without evidence for a kind (used by epistrap.belief.teacher)."""
    belief.reset(1)
    d, a = int(belief.spec.obs_dim), int(belief.spec.act_dim)
    return belief.step(np.zeros((1, d), np.float32), np.zeros((1, a), np.float32))


def n_features(belief, n_envs: int = 1) -> int:
    """F of :func:`policy_features` for this belief (one dummy step on a scratch batch)."""
    return int(policy_features(blank_posterior(belief)).shape[1])
