"""A policy that reads the belief (issue #21; RMA's recipe, Kumar et al. 2021: the policy
conditioned on an estimate of the environment's parameters): ``agent.belief_input=walker2d``
appends :func:`policy_features` of the frozen belief's posterior q_t(θ) to the observation, in
training (:class:`BeliefFeatures`, over the whole vector env, one batched belief step per env
step) and in evaluation (:class:`BeliefInput`, inside the checkpoint's runner), with the same
inputs: o_t and the action the policy sent at t − 1 (zeros at an episode's start). The belief
is frozen, so the PPO update reads the features stored with each observation; nothing here reads
the privileged channel.
"""

from __future__ import annotations

import gymnasium as gym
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


class BeliefInput:
    """Evaluation side: ``features(obs [N, d]) -> [N, F]`` for the actions ``record`` saw."""

    def __init__(self, name: str, obs_dim: int, act_dim: int, n: int, env_id: str | None = None):
        self.belief = load(name, obs_dim, env_id)
        self.obs_dim, self.n = int(obs_dim), int(n)
        self.prev = np.zeros((self.n, int(act_dim)), np.float32)
        self.belief.reset(self.n)

    def reset(self, envs=None) -> None:
        if envs is None:
            self.belief.reset(self.n)
            self.prev[:] = 0.0
            return
        mask = np.zeros(self.n, dtype=bool)
        mask[np.asarray(envs)] = True
        self.belief.reset(mask)
        self.prev[mask] = 0.0

    def features(self, obs: np.ndarray) -> np.ndarray:
        return policy_features(self.belief.step(np.asarray(obs)[:, : self.obs_dim], self.prev))

    def record(self, actions: np.ndarray) -> None:
        self.prev = np.asarray(actions, dtype=np.float32).reshape(self.n, -1).copy()


class BeliefFeatures(gym.vector.VectorWrapper):
    """Training side: the vector env's observations get the belief's features appended. With
    gymnasium's same-step autoreset an env that ends returns its next episode's first
    observation: its belief restarts there, with a zero previous action."""

    def __init__(self, env: gym.vector.VectorEnv, name: str, obs_dim: int, env_id=None):
        super().__init__(env)
        self.belief = load(name, obs_dim, env_id)
        self.obs_dim, self.n_envs = int(obs_dim), env.num_envs
        f = n_features(self.belief)
        low, high = env.single_observation_space.low, env.single_observation_space.high
        self.single_observation_space = gym.spaces.Box(
            np.concatenate([low, np.full(f, -np.inf)]), np.concatenate([high, np.full(f, np.inf)]),
            dtype=np.float64,
        )  # fmt: skip
        self.observation_space = gym.vector.utils.batch_space(
            self.single_observation_space, self.n_envs
        )

    @property
    def autoreset_mode(self):  # TorchRL's GymWrapper reads it off the vector env
        return self.env.autoreset_mode

    def _with(self, obs: np.ndarray, prev: np.ndarray) -> np.ndarray:
        post = self.belief.step(obs[:, : self.obs_dim].astype(np.float32), prev)
        self.last = policy_features(post)
        return np.concatenate([obs, self.last], axis=1)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.belief.reset(self.n_envs)
        zeros = np.zeros((self.n_envs, self.env.single_action_space.shape[0]), np.float32)
        return self._with(obs, zeros), info

    def step(self, actions):
        obs, reward, terminated, truncated, info = self.env.step(actions)
        done = np.logical_or(terminated, truncated)
        prev = np.asarray(actions, dtype=np.float32).copy()
        if done.any():  # same-step autoreset: obs[done] opens a new episode
            self._final_obs(info, done)
            self.belief.reset(done)
            prev[done] = 0.0
        return self._with(obs, prev), reward, terminated, truncated, info

    def _final_obs(self, info: dict, done: np.ndarray) -> None:
        """An ended episode's last observation (what a truncation bootstraps from) gets the
        features of the step before it: the belief is not stepped on it."""
        final = info.get("final_obs")
        if final is None:
            return
        for i in np.flatnonzero(done):
            if final[i] is not None:
                final[i] = np.concatenate([np.asarray(final[i]), self.last[i]])
