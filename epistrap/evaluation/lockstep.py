"""Several evaluations (jobs of a sweep) stepped in lockstep with one policy call per step.

A job of the paper grid steps 32 envs, and a batched policy call costs about as much for 32
rows as for 256 (per-call overhead, not arithmetic: docs/benchmarks.md). So a sweep worker
builds one :class:`~epistrap.evaluation.driver.Evaluation` per job — its own envs, κ, regime,
metrics and trace, exactly as alone — and :func:`run_lockstep` calls the shared actor once per
step for the rows of every job, handing each job its slice of the actions.

Each row keeps its own recurrent state and its own action-noise generator (seeded with the
row's episode seed), so a job's rows see what they would see alone; the results equal the
per-job evaluation where the policy's matmuls are batch-invariant (bit for bit on the CPUs we
measured: tests/test_lockstep.py compares them within a tolerance, not bitwise).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from epistrap.evaluation.components import RegimeTracker
from epistrap.evaluation.step import HalfStep, KappaOut
from epistrap.policy.protocol import act_batch, agent_memory, start_batch
from epistrap.utils.progress import progress_bar


class SharedPolicy:
    """One protocol agent over the rows of several jobs; :meth:`view` gives a job its rows."""

    def __init__(self, agent):
        self.agent, self.act_dim = agent, 0
        self.views: list[RowView] = []
        self.n = 0
        self._memory: np.ndarray | None = None
        self._memory_fresh = False

    def view(self) -> RowView:
        v = RowView(self)
        self.views.append(v)
        return v

    def start(self, rows: list[int], seeds: list[int], act_dim: int) -> None:
        """Bind view j to ``rows[j]`` consecutive rows and start every row's episode."""
        offset, self.act_dim = 0, int(act_dim)
        for v, n in zip(self.views, rows, strict=True):
            v.offset, v.n = offset, int(n)
            offset += int(n)
        self.n = offset
        start_batch(self.agent, self.n, seeds=seeds)

    def act(self, obs: np.ndarray) -> np.ndarray:
        self._memory_fresh = False
        return act_batch(self.agent, obs, self.act_dim)

    def memory_rows(self, offset: int, n: int) -> np.ndarray | None:
        if not self._memory_fresh:  # once per step, however many jobs ask
            self._memory, self._memory_fresh = agent_memory(self.agent, self.n), True
        return None if self._memory is None else self._memory[offset : offset + n]


@dataclass
class RowView:
    """A job's rows of a :class:`SharedPolicy`: its recurrent memory (for the memory probe).
    Acting goes through the shared call, never through a view."""

    shared: SharedPolicy
    offset: int = 0
    n: int = 0

    def act(self, obs):
        raise RuntimeError("a RowView does not act: run_lockstep calls the shared policy")

    def memory(self) -> np.ndarray | None:
        return self.shared.memory_rows(self.offset, self.n)


class FusedKappa:
    """One κ call per step for the jobs whose trackers are :attr:`KappaTracker.fusable` over
    the same pre-trained estimator: one clone reset for all their rows, each row with its own
    job's masked dims, delay and onset. Returns each job's :class:`KappaOut`."""

    def __init__(self, evals: list):
        trackers = [ev.kappa for ev in evals]
        self.bounds = np.cumsum([0] + [ev.batch.n for ev in evals])
        self.onset = np.repeat([ev.batch.onset for ev in evals], np.diff(self.bounds))  # per row
        self.est = trackers[0].groups[0][1].clone()
        self.est.reset(int(self.bounds[-1]))
        self.masked = np.concatenate([tr.groups[0][2] for tr in trackers])
        self.delays = np.concatenate([tr.groups[0][3] for tr in trackers])
        self.regime = None  # one regime call too, where every job's regime is configured alike
        if len({_regime_key(ev.regime) for ev in evals}) == 1:
            r = evals[0].regime
            self.regime = RegimeTracker(r.cfg, int(self.bounds[-1]), r.tau_low, r.tau_high,
                                        r.alpha_auto)  # fmt: skip

    @staticmethod
    def groups(evals: list) -> list[list[int]]:
        """Indices of ``evals`` that can share a call (same base estimator), two or more."""
        by_base: dict[int, list[int]] = {}
        for j, ev in enumerate(evals):
            if ev.kappa.active and ev.kappa.fusable:
                by_base.setdefault(id(ev.kappa.base), []).append(j)
        return [js for js in by_base.values() if len(js) > 1]

    def step(self, t: int, parts: list) -> list[KappaOut]:
        """``parts``: each job's HalfStep of step t, in the order the jobs were given."""
        cat = np.concatenate
        stepped, onset = cat([p.stepped for p in parts]), self.onset
        o = self.est.step(
            cat([p.obs for p in parts]), cat([p.act for p in parts]),
            cat([p.env.next_obs for p in parts]), (t >= onset) & stepped,
            masked_dims=self.masked, delay_steps=self.delays,
            mask_active=(t + 1 >= onset) & stepped,
        )  # fmt: skip
        out = []
        for lo, hi in zip(self.bounds[:-1], self.bounds[1:], strict=True):
            k = KappaOut.empty(hi - lo)
            k.sigma_theta[:], k.sigma_s[:], k.kappa[:] = (
                o["sigma_theta"][lo:hi],
                o["sigma_s"][lo:hi],
                o["kappa"][lo:hi],
            )
            k.z_theta[:] = o["z_theta"][lo:hi]
            if "info_gain" in o:
                k.info_gain[:] = o["info_gain"][lo:hi]
            out.append(k)
        return out


def share_rows(evals: list) -> int:
    """Let each row that an earlier job of this lockstep simulates too — same env, same
    condition halves, same episode seed (:meth:`EnvBatch.row_keys`), both jobs acting with the
    shared policy alone (:attr:`Evaluation.acts_as_policy`) — take its steps from that job's
    row instead of simulating them. In the paper grid a chunk of one seed's configurations
    repeats C1 in every job, C2 in jobs of one observation half, C3 in jobs of one dynamics
    half. Returns the number of rows mirrored."""
    first: dict[str, tuple[int, int]] = {}
    mirrored = 0
    for j, ev in enumerate(evals):
        if not ev.acts_as_policy:
            continue
        by_source: dict[int, tuple[list[int], list[int]]] = {}
        for r, key in enumerate(ev.batch.row_keys()):
            if key is None:
                continue
            if key not in first:
                first[key] = (j, r)
                continue
            src_j, src_r = first[key]
            rows, src_rows = by_source.setdefault(src_j, ([], []))
            rows.append(r)
            src_rows.append(src_r)
        for src_j, (rows, src_rows) in by_source.items():
            ev.batch.mirror(rows, evals[src_j].batch, src_rows)
            mirrored += len(rows)
    return mirrored


def run_lockstep(evals: list, shared: SharedPolicy, progress: bool = False,
                 share: bool = True) -> None:  # fmt: skip
    """Roll out ``evals`` (built with ``runner=shared.view()`` in this order) step by step:
    one shared policy call over all their rows (ended jobs' rows included: the call costs the
    same), then each job that still has a live env steps with its slice. A job's
    ``policy_s`` gets its row share of each shared call. ``share``: rows that several jobs
    simulate alike are simulated once (:func:`share_rows`)."""
    if share:
        share_rows(evals)
    seeds = [s for ev in evals for s in ev.batch.seeds()]
    shared.start([ev.batch.n for ev in evals], seeds, evals[0].act_dim)
    obs = [ev.batch.reset() for ev in evals]
    bounds = np.cumsum([0] + [ev.batch.n for ev in evals])
    max_t = max(ev.max_t for ev in evals)
    bar = progress_bar(total=max_t, desc="evaluate", unit="step", disable=not progress, leave=False)
    fused = [(js, FusedKappa([evals[j] for j in js])) for js in FusedKappa.groups(evals)]
    alone = set(range(len(evals))) - {j for js, _ in fused for j in js}
    for t in range(max_t):
        live = [j for j, ev in enumerate(evals) if t < ev.max_t and ev.batch.alive.any()]
        if not live:
            break
        t0 = time.perf_counter()
        if evals[0].oracle:  # an RMA teacher's true θ, every job's rows (agents/oracle.py)
            parts_of = [ev.batch.privileged_inputs() for ev in evals]
            shared.agent.see_privileged([p for rows, _ in parts_of for p in rows],
                                        np.concatenate([f for _, f in parts_of]))  # fmt: skip
        act = shared.act(np.concatenate(obs))
        share = (time.perf_counter() - t0) / shared.n
        parts: dict[int, object] = {}
        for j in live:
            ev, lo, hi = evals[j], bounds[j], bounds[j + 1]
            ev.timing["policy_s"] += share * (hi - lo)
            if j in alone:
                obs[j] = ev.observe(ev.step(t, obs[j], act=act[lo:hi]))
            else:
                parts[j] = ev.act_and_step(t, obs[j], act=act[lo:hi])
        for js, kappa in fused:
            if any(j in parts for j in js):
                _fused_kappa_step(t, [evals[j] for j in js], js, parts, obs, kappa)
        bar.update(1)
    bar.close()
    for ev in evals:
        ev.finish()


def _fused_kappa_step(t: int, evals: list, js: list[int], parts: dict, obs: list,
                      kappa: FusedKappa) -> None:  # fmt: skip
    """One κ call for a fused group; jobs that ended give a step where no env stepped."""
    half = [parts[j] if j in parts else _idle(ev, t, obs[j])
            for ev, j in zip(evals, js, strict=True)]  # fmt: skip
    t0 = time.perf_counter()
    outs = kappa.step(t, half)
    share = (time.perf_counter() - t0) / kappa.bounds[-1]
    regime = None
    if kappa.regime is not None:
        regime = kappa.regime.step(np.concatenate([k.kappa for k in outs]),
                                   np.concatenate([h.stepped for h in half]))  # fmt: skip
    for ev, j, lo, hi, k in zip(evals, js, kappa.bounds[:-1], kappa.bounds[1:], outs, strict=True):
        if j in parts:
            ev.timing["kappa_s"] += share * (hi - lo)
            mine = None if regime is None else tuple(a[lo:hi] for a in regime)
            obs[j] = ev.observe(ev.complete(parts[j], k, regime=mine))


def _regime_key(r: RegimeTracker) -> str:
    return json.dumps([r.cfg, r.tau_low, r.tau_high, repr(r.alpha_auto)], sort_keys=True,
                      default=str)  # fmt: skip


def _idle(ev, t: int, obs: np.ndarray) -> HalfStep:
    """The half step of a job whose envs have all ended (its κ rows are fed, not read)."""
    n = ev.batch.n
    none = np.zeros(n, dtype=bool)
    env = SimpleNamespace(next_obs=obs)
    return HalfStep(t, obs, none, np.zeros((n, ev.act_dim)), none, None, None, None, env)
