"""The envs of one evaluation: |conditions| x episodes stressor-wrapped envs stepped in lockstep,
paired (episode e resets with the same seed under every condition), with the risk cost scored
from the privileged true positions."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from epistrap.envs import make_env, stressor_summary
from epistrap.envs.make import compiled_models, make_base_env, wrap_stressor
from epistrap.envs.risk import plain_risk, step_cost


def episode_seed(seed: int, episode: int) -> int:
    return int(seed) * 10_007 + int(episode)


@dataclass
class EnvStep:
    """One step of the batch: arrays over all envs (envs that did not step keep obs, 0 reward)."""

    next_obs: np.ndarray
    reward: np.ndarray
    vx: np.ndarray
    cost: np.ndarray
    theta: dict[int, dict]


class EnvBatch:
    """Builds, resets and steps the envs; tracks which are alive, returns, lengths and falls."""

    def __init__(self, cfg, conditions, episodes: int):
        self.cfg, self.seed = cfg, int(cfg.seed)
        st = cfg.stressor
        self.onset = int(st.onset) if st is not None else 0
        self.jobs = [(c, e) for c in conditions for e in range(episodes)]
        self.envs = self._build(cfg.env, st)
        self.n = len(self.envs)
        self.obs_dim = self.envs[0].observation_space.shape[0]
        self.info_of = [stressor_summary(st, cfg.env, self.obs_dim, c) for c, _ in self.jobs]
        self.risk = plain_risk(cfg.env.risk)
        self.alive = np.ones(self.n, dtype=bool)
        self.ret, self.fell = np.zeros(self.n), np.zeros(self.n, dtype=bool)
        self.length = np.zeros(self.n, dtype=int)
        self._qpos: np.ndarray | None = None
        self._terminated = np.zeros(self.n, dtype=bool)

    def _build(self, env_cfg, st) -> list:
        """One env per (condition, episode); the first is validated against its model (the
        rest share env, stressor and model), and all copy one compiled MuJoCo model."""
        with compiled_models():
            first = make_env(env_cfg, st, self.jobs[0][0])
            rest = [wrap_stressor(make_base_env(env_cfg), st, env_cfg, c) for c, _ in self.jobs[1:]]
        return [first, *rest]

    @property
    def action_space(self):
        return self.envs[0].action_space

    def seeds(self) -> list[int]:
        return [episode_seed(self.seed, e) for _, e in self.jobs]

    def reset(self) -> np.ndarray:
        seeds = self.seeds()
        return np.stack([env.reset(seed=s)[0] for env, s in zip(self.envs, seeds, strict=True)])

    def step(self, obs: np.ndarray, act: np.ndarray) -> EnvStep:
        """Step every alive env once; ended envs leave ``alive``."""
        n = self.n
        next_obs, reward, vx, cost = obs.copy(), np.zeros(n), np.zeros(n), np.zeros(n)
        theta: dict[int, dict] = {}
        stepping = np.flatnonzero(self.alive)
        for i in stepping:
            o, r, term, trunc, info = self.envs[i].step(act[i])
            priv = info["privileged"]
            next_obs[i], reward[i], vx[i] = o, r, priv["vx"]
            if self._qpos is None:
                self._qpos = np.zeros((n, len(priv["qpos"])))
            self._qpos[i], self._terminated[i] = priv["qpos"], term
            theta[int(i)] = priv["theta"]
            self.ret[i] += r
            self.length[i] += 1
            if term or trunc:
                self.alive[i] = False
                self.fell[i] = bool(term)
        # one call for all envs (a per-env call cost 62 % of the env time)
        cost[stepping] = step_cost(self._qpos[stepping], self._terminated[stepping], self.risk)
        return EnvStep(next_obs, reward, vx, cost, theta)
