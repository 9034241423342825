"""The envs of one evaluation: |conditions| x episodes stressor-wrapped envs stepped in lockstep,
paired (episode e resets with the same seed under every condition), with the risk cost scored
from the privileged true positions."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
from omegaconf import OmegaConf

from epistrap.envs import make_env, stressor_summary
from epistrap.envs.make import compiled_models, condition_halves, make_base_env, wrap_stressor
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
        #: rows another batch simulates (:meth:`mirror`): [(rows, source batch, its rows)]
        self._mirrors: list[tuple[np.ndarray, EnvBatch, np.ndarray]] = []
        self._own = np.ones(self.n, dtype=bool)
        self.steps_taken = 0  # batch steps so far; a mirror's source is one ahead at its step
        self.simulated = 0  # env steps this batch simulated itself (mirrored rows excluded)
        self.last: EnvStep | None = None
        self.last_act: np.ndarray | None = None
        self._reset_obs: np.ndarray | None = None
        #: each row's last info["privileged"] and whether it is at a reset (oracle_theta only)
        self.privileged: list[dict] = [{} for _ in range(self.n)]
        self.at_reset = np.ones(self.n, dtype=bool)

    def _build(self, env_cfg, st) -> list:
        """The first condition x episode's env, validated against its model; the others are
        built at :meth:`reset` (:meth:`_build_rest`), rows mirrored from another batch never."""
        with compiled_models():
            return [make_env(env_cfg, st, self.jobs[0][0])] + [None] * (len(self.jobs) - 1)

    def _build_rest(self) -> None:
        """The own rows' envs not built yet: they share env, stressor and one compiled model
        with the first (validated) one."""
        env_cfg, st = self.cfg.env, self.cfg.stressor
        missing = [i for i, env in enumerate(self.envs) if env is None and self._own[i]]
        if not missing:
            return
        with compiled_models():
            for i in missing:
                self.envs[i] = wrap_stressor(make_base_env(env_cfg), st, env_cfg, self.jobs[i][0])

    @property
    def action_space(self):
        return self.envs[0].action_space

    def privileged_inputs(self) -> tuple[list[dict], np.ndarray]:
        """(each row's last ``info["privileged"]``, whether it is at a reset): what an RMA
        teacher reads under ``oracle_theta`` (evaluator-only; never the agent's own input)."""
        return self.privileged, self.at_reset.copy()

    def seeds(self) -> list[int]:
        return [episode_seed(self.seed, e) for _, e in self.jobs]

    def row_keys(self) -> list[str | None]:
        """What each row simulates — the env config, its condition's stressor halves (and the
        stressor's other fields), its episode seed — or None where this batch is not shareable
        (randomised stressors). Rows with one key step alike under the same actions."""
        if self.cfg.get("randomize") is not None:
            return [None] * self.n
        plain = OmegaConf.to_container
        env = plain(self.cfg.env, resolve=True)
        st = self.cfg.stressor
        st = plain(st, resolve=True) if st is not None else None
        keys = []
        for (c, _), seed in zip(self.jobs, self.seeds(), strict=True):
            part = None
            if st is not None:
                obs_on, dyn_on = condition_halves(c)
                off = {"name", "condition"}  # labels; and the halves this condition leaves off
                off |= set() if obs_on else {"observation"}
                off |= set() if dyn_on else {"dynamics"}
                part = {k: v for k, v in st.items() if k not in off}
            keys.append(json.dumps([env, c, part, seed], sort_keys=True, default=str))
        return keys

    def mirror(self, rows, source: EnvBatch, source_rows) -> None:
        """Take ``rows``' steps from ``source``'s ``source_rows`` (same :meth:`row_keys`)
        instead of simulating them: ``source`` must reset and step before this batch does."""
        rows, source_rows = np.asarray(rows, dtype=int), np.asarray(source_rows, dtype=int)
        self._mirrors.append((rows, source, source_rows))
        self._own[rows] = False

    def shared_actions(self, act: np.ndarray) -> np.ndarray:
        """``act`` with each alive mirrored row's action its source's (which it executes)."""
        if not self._mirrors:
            return act
        act = act.copy()
        for rows, src, src_rows in self._mirrors:
            live = self.alive[rows]
            if live.any():
                act[rows[live]] = src.last_act[src_rows[live]]
        return act

    def reset(self) -> np.ndarray:
        self._build_rest()
        seeds = self.seeds()
        obs = [None] * self.n
        for i, (env, s, own) in enumerate(zip(self.envs, seeds, self._own, strict=True)):
            if own:
                obs[i], info = env.reset(seed=s)
                self.privileged[i] = info.get("privileged") or {}
        for rows, src, src_rows in self._mirrors:
            for i, k in zip(rows, src_rows, strict=True):
                obs[i], self.privileged[i] = src._reset_obs[k], src.privileged[k]
        self.at_reset[:] = True
        self._reset_obs = np.stack(obs)
        return self._reset_obs.copy()

    def step(self, obs: np.ndarray, act: np.ndarray) -> EnvStep:
        """Step every alive env once (mirrored rows: copied from their source's step); ended
        envs leave ``alive``."""
        n = self.n
        next_obs, reward, vx, cost = obs.copy(), np.zeros(n), np.zeros(n), np.zeros(n)
        theta: dict[int, dict] = {}
        stepping = np.flatnonzero(self.alive & self._own)
        self.simulated += len(stepping)
        for i in stepping:
            o, r, term, trunc, info = self.envs[i].step(act[i])
            priv = self.privileged[i] = info["privileged"]
            self.at_reset[i] = False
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
        if len(stepping):
            cost[stepping] = step_cost(self._qpos[stepping], self._terminated[stepping], self.risk)
        out = EnvStep(next_obs, reward, vx, cost, theta)
        self._copy_mirrored(out)
        self.steps_taken += 1
        self.last, self.last_act = out, act
        return out

    def _copy_mirrored(self, out: EnvStep) -> None:
        """Each alive mirrored row's step, as its source row made it at this step."""
        for rows, src, src_rows in self._mirrors:
            live = self.alive[rows]
            r, k = rows[live], src_rows[live]
            if not len(r):
                continue
            if src.steps_taken != self.steps_taken + 1:
                raise RuntimeError("a mirrored row's source batch has not made this step")
            last = src.last
            for a in ("next_obs", "reward", "vx", "cost"):
                getattr(out, a)[r] = getattr(last, a)[k]
            out.theta.update({int(i): last.theta[int(j)] for i, j in zip(r, k, strict=True)})
            for i, j in zip(r, k, strict=True):
                self.privileged[i] = src.privileged[j]
            self.at_reset[r] = False
            self.ret[r], self.length[r] = src.ret[k], src.length[k]
            self.alive[r], self.fell[r] = src.alive[k], src.fell[k]
