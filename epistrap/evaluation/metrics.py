"""Evaluation metrics: each owns its ``episodes.csv`` columns (declared in
:data:`epistrap.contracts.EPISODE_WRITTEN`) and sees every step through :meth:`Metric.on_step`.
A new column is one new metric class (plus its contract entry), registered in :data:`METRICS`.

Row values keep the exact Python/NumPy types the evaluator always wrote (ints stay ints where
every episode has one, NaN makes a float column), so the CSVs are unchanged byte for byte."""

from __future__ import annotations

from functools import cached_property

import numpy as np

from epistrap.contracts import REGIME_NAMES
from epistrap.evaluation.step import StepData

RECOVERY_STEPS = 10  # κ must stay out of High this many steps to count as recovered


class Metric:
    """Base: per-env accumulators over one batch of ``n`` envs."""

    #: the episodes.csv columns this metric writes (in :meth:`row`)
    columns: tuple[str, ...] = ()

    def __init__(self, batch, onset: int):
        self.batch, self.n, self.onset = batch, batch.n, onset

    def on_step(self, s: StepData) -> None:
        """Accumulate step ``s``."""

    def finish(self) -> None:
        """After the last step (e.g. fit a probe over all steps)."""

    def row(self, i: int) -> dict:
        """This metric's columns for env ``i``'s episode."""
        raise NotImplementedError

    def summary(self) -> dict:
        """Keys this metric adds to summary.json (none by default)."""
        return {}


def _ratio(num, den):
    return num / den if den else np.nan


class Identity(Metric):
    columns = ("condition", "episode", "episode_seed")

    @cached_property
    def seeds(self) -> list[int]:  # once per batch, not once per env's row
        return self.batch.seeds()

    def row(self, i):
        c, e = self.batch.jobs[i]
        return {"condition": c, "episode": e, "episode_seed": self.seeds[i]}


class Returns(Metric):
    """Return, length and falls (the batch counts them while it steps)."""

    columns = ("return", "length", "fell")

    def row(self, i):
        b = self.batch
        return {"return": b.ret[i], "length": int(b.length[i]), "fell": bool(b.fell[i])}


class KappaPostOnset(Metric):
    """Mean κ, σ_θ and σ_s over the post-onset steps (paper Sec. 2.2)."""

    columns = ("kappa_mean_post_onset", "sigma_theta_mean_post_onset", "sigma_s_post_onset")

    def __init__(self, batch, onset):
        super().__init__(batch, onset)
        self.sums, self.count = np.zeros((3, self.n)), np.zeros(self.n)

    def on_step(self, s):
        k, p = s.kappa, s.post
        for j, v in enumerate((k.kappa, k.sigma_theta, k.sigma_s)):
            self.sums[j, p] += v[p]
        self.count[p] += 1

    def row(self, i):
        return {c: _ratio(self.sums[j, i], self.count[i]) for j, c in enumerate(self.columns)}


class ForwardVelocity(Metric):
    columns = ("vx_mean",)

    def __init__(self, batch, onset):
        super().__init__(batch, onset)
        self.total = np.zeros(self.n)

    def on_step(self, s):
        self.total[s.stepped] += s.vx[s.stepped]

    def row(self, i):
        return {"vx_mean": self.total[i] / max(self.batch.length[i], 1)}


class ActionRoughness(Metric):
    """Mean squared step-to-step change of the applied actions (CAPS's temporal term)."""

    columns = ("action_roughness",)

    def __init__(self, batch, onset):
        super().__init__(batch, onset)
        self.total, self.last = np.zeros(self.n), None

    def on_step(self, s):
        if self.last is not None:
            self.total[s.stepped] += np.mean((s.act - self.last) ** 2, -1)[s.stepped]
        self.last = np.array(s.act, dtype=float)

    def row(self, i):
        length = self.batch.length[i]
        return {"action_roughness": self.total[i] / (length - 1) if length > 1 else np.nan}


class RiskCost(Metric):
    """Risk cost and δ(κ)-budget violations after onset (the adaptive budget, paper Sec. 3)."""

    columns = ("cost_sum", "cost_per_1000", "violations", "violation_rate")

    def __init__(self, batch, onset):
        super().__init__(batch, onset)
        self.cost, self.viol, self.post = np.zeros(self.n), np.zeros(self.n), np.zeros(self.n)

    def on_step(self, s):
        self.cost[s.stepped] += s.cost[s.stepped]
        self.viol[s.post] += s.cost[s.post] > s.delta[s.post]
        self.post[s.post] += 1

    def row(self, i):
        length = max(self.batch.length[i], 1)
        return {
            "cost_sum": self.cost[i],
            "cost_per_1000": 1000 * self.cost[i] / length,
            "violations": int(self.viol[i]),
            "violation_rate": _ratio(self.viol[i], self.post[i]),
        }


class DISFraction(Metric):
    columns = ("dis_frac",)

    def __init__(self, batch, onset):
        super().__init__(batch, onset)
        self.count = np.zeros(self.n)

    def on_step(self, s):
        self.count[s.stepped] += s.dis[s.stepped]

    def row(self, i):
        return {"dis_frac": self.count[i] / max(self.batch.length[i], 1)}


class KappaRecovery(Metric):
    """Whether κ entered High after onset, and the steps from onset until it left High for
    good (:data:`RECOVERY_STEPS` steps out of High in a row)."""

    columns = ("entered_high", "kappa_recovery_steps")

    def __init__(self, batch, onset):
        super().__init__(batch, onset)
        self.entered, self.recovered = np.full(self.n, -1), np.full(self.n, -1)
        self.calm = np.zeros(self.n, dtype=int)

    def on_step(self, s):
        high = s.regime == 2
        new_high = s.post & high & (self.entered < 0)
        self.entered[new_high] = s.t
        watch = s.post & (self.entered >= 0) & (self.recovered < 0)
        self.calm[watch] = np.where(high[watch], 0, self.calm[watch] + 1)
        done = watch & (self.calm >= RECOVERY_STEPS)
        self.recovered[done] = s.t - RECOVERY_STEPS + 1

    def row(self, i):
        rec = self.recovered[i]
        return {
            "entered_high": bool(self.entered[i] >= 0),
            "kappa_recovery_steps": rec - self.onset if rec >= 0 else np.nan,
        }


class RegimeOccupancy(Metric):
    """Fraction of post-onset steps in each regime."""

    columns = tuple(f"frac_{name}" for name in REGIME_NAMES)

    def __init__(self, batch, onset):
        super().__init__(batch, onset)
        self.count, self.post = np.zeros((self.n, 3)), np.zeros(self.n)

    def on_step(self, s):
        self.count[s.post, s.regime[s.post]] += 1
        self.post[s.post] += 1

    def row(self, i):
        return {c: _ratio(self.count[i, j], self.post[i]) for j, c in enumerate(self.columns)}


class EpistemicGap(Metric):
    """Ridge probe from the actor's recurrent state to the true θ
    (:mod:`epistrap.analysis.probe`): the gap per window of steps since onset, per episode and
    pooled (summary.json ``epistemic_gap``). Memoryless actors leave it NaN."""

    def __init__(self, batch, onset):
        from epistrap.analysis.probe import WINDOWS, window_name

        super().__init__(batch, onset)
        self.windows = [window_name(lo, hi) for lo, hi in WINDOWS]
        self.columns = tuple(f"epistemic_gap_{w}" for w in self.windows)
        self.h: list = []  # actor memory, true θ, (env, t) per alive step
        self.theta: list = []
        self.where: list = []
        self.gaps, self.pooled = np.full((self.n, len(self.windows)), np.nan), {}

    def on_step(self, s):
        if s.memory is None:
            return
        for i, th in s.theta.items():
            self.h.append(s.memory[i])
            self.theta.append(th)
            self.where.append((i, s.t))

    def finish(self):
        from epistrap.analysis.probe import probe_gap, theta_matrix, window_gaps

        if not self.where:
            return
        rows = np.array(self.where)
        y, _ = theta_matrix(self.theta, rows[:, 1] < self.onset)
        episode_of = np.array([self.batch.jobs[i][1] for i in rows[:, 0]])
        gap = probe_gap(np.stack(self.h), y, episode_of)
        since = rows[:, 1] - self.onset
        self.pooled = window_gaps(gap, since)
        for i in range(self.n):
            m = rows[:, 0] == i
            for j, g in enumerate(window_gaps(gap[m], since[m]).values()):
                self.gaps[i, j] = g

    def row(self, i):
        return {c: self.gaps[i, j] for j, c in enumerate(self.columns)}

    def summary(self):
        return {"epistemic_gap": self.pooled}


class ProbeBehaviour(Metric):
    """DIS detected from behaviour (epistrap.evaluation.probe, paper Sec. 5.4): the executed
    actions' mean information gain and rank before (``probe_*_pre``, t < onset) and after
    (``probe_*_post``, t >= onset) the onset."""

    columns = ("probe_info_gain_pre", "probe_info_gain_post", "probe_rank_pre", "probe_rank_post")

    def __init__(self, batch, onset):
        super().__init__(batch, onset)
        self.sums = np.zeros((2, 2, self.n))  # [ig | rank, pre | post, env]
        self.counts = np.zeros((2, 2, self.n))

    def on_step(self, s):
        pre = s.stepped & ~s.post
        values = (s.kappa.info_gain, s.probe_rank)
        for j, v in enumerate(values):
            if v is None:
                continue
            for h, sel in enumerate((pre, s.post)):
                ok = sel & np.isfinite(v)
                self.sums[j, h, ok] += v[ok]
                self.counts[j, h, ok] += 1

    def row(self, i):
        return {
            c: _ratio(self.sums[j, h, i], self.counts[j, h, i])
            for c, (j, h) in zip(self.columns, [(0, 0), (0, 1), (1, 0), (1, 1)], strict=True)
        }


#: the metrics every evaluation runs, in the order of their columns in episodes.csv
METRICS: list[type[Metric]] = [
    Identity,
    Returns,
    KappaPostOnset,
    ForwardVelocity,
    ActionRoughness,
    RiskCost,
    DISFraction,
    KappaRecovery,
    EpistemicGap,
    RegimeOccupancy,
    ProbeBehaviour,
]
