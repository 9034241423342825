"""The evaluation driver: one loop that steps the envs of every condition x episode in
lockstep, calls the components (policy, DIS, env batch, κ, regime) and hands each step's
:class:`~epistrap.evaluation.step.StepData` to the metrics and the trace recorder."""

from __future__ import annotations

import time

import numpy as np
import pandas as pd
import torch

from epistrap.evaluation.components import DISStep, KappaTracker, RegimeTracker
from epistrap.evaluation.envbatch import EnvBatch
from epistrap.evaluation.metrics import METRICS, Metric
from epistrap.evaluation.step import HalfStep, KappaOut, StepData
from epistrap.evaluation.trace import TraceRecorder
from epistrap.policy.adapters.checkpoint import RunnerAgent
from epistrap.policy.protocol import (
    act_batch,
    agent_memory,
    check_agent,
    set_deterministic,
    start_batch,
)
from epistrap.utils import EpistrapError
from epistrap.utils.progress import progress_bar

TIMERS = ("policy_s", "env_s", "kappa_s")


class Evaluation:
    """The components of one run, built once; :meth:`run` rolls it out."""

    def __init__(self, cfg, actor, *, conditions, episodes, estimator, trace_episodes,
                 tau_low, tau_high, trained, metrics, belief=None, runner=None):  # fmt: skip
        self.batch = b = EnvBatch(cfg, conditions, episodes)
        if runner is None:  # else: this job's rows of a policy shared by several (lockstep.py)
            runner = policy_agent(actor, bool(cfg.deterministic))
            start_batch(runner, b.n, seeds=b.seeds())  # paired action noise too
        self.runner = runner
        self.act_dim = int(b.action_space.shape[0])
        self.kappa = KappaTracker(estimator, b.jobs, b.info_of, b.obs_dim, cfg.kappa)
        lam, alpha_auto = trained.get("lambda", np.nan), trained.get("alpha_auto", np.nan)
        self.regime = RegimeTracker(cfg.regime, b.n, tau_low, tau_high, alpha_auto)
        self.dis = self.dis_theta = None
        if cfg.regime.name == "adaptive":
            self._make_dis(cfg, b, belief)
        self.probe = self.theta_info = None
        self._make_probe(cfg, b, belief)
        self.metrics: list[Metric] = [m(b, b.onset) for m in metrics]
        self.belief = None
        if belief is not None:  # beside the agent, never shown to it (#20)
            from epistrap.evaluation.belief import BeliefMetric, BeliefTracker

            self.belief = BeliefTracker(belief, b.n, self.act_dim)
            self.metrics.append(BeliefMetric(b, b.onset, self.belief))
        self.trace = TraceRecorder(b.jobs, trace_episodes, self.kappa.active, float(lam))
        self.timing = dict.fromkeys(TIMERS, 0.0)
        for name, on in (("belief_s", self.belief), ("probe_s", self.probe)):
            if on is not None:
                self.timing[name] = 0.0
        self.max_t = int(cfg.env.max_episode_steps)
        self.oracle = bool(cfg.get("oracle_theta", False))
        self.dis_trigger = cfg.regime.get("dis_trigger", "kappa")
        self.dis_uncertainty = cfg.regime.get("dis_uncertainty", 0.2)

    @property
    def acts_as_policy(self) -> bool:
        """Whether the executed actions are the policy's alone (no DIS): then a row's steps
        depend only on its env and the policy, and jobs may share rows (lockstep.share_rows)."""
        return self.dis is None and self.dis_theta is None

    def _make_probe(self, cfg, b, belief) -> None:
        """DIS detected from behaviour (evaluation/probe.py): ranked by the online ensemble's
        information gain (probe_source=ensemble) or by the information about θ under the
        belief (probe_source=theta: needs belief=)."""
        from epistrap.evaluation.probe import ProbeScorer, ThetaInformation

        k, source = int(cfg.get("probe_candidates", 0)), str(cfg.get("probe_source", "ensemble"))
        if source not in ("ensemble", "theta"):
            raise EpistrapError(f"probe_source={source!r}: expected ensemble or theta")
        if source == "theta" and belief is None:
            raise EpistrapError("probe_source=theta ranks by the belief's θ: add belief=walker2d")
        if k <= 0 or (source == "ensemble" and not self.kappa.gives_info_gain):
            return
        instrument = self.kappa
        if source == "theta":
            from epistrap.belief.predictive import load
            from epistrap.regime.dis_theta import resolve_theta_model

            model = load(resolve_theta_model(str(cfg.regime.get("theta_model", "walker2d"))))
            instrument = self.theta_info = ThetaInformation(
                model, belief.spec.max_delay, b.n, self.act_dim, 16, cfg.seed
            )
        noise, space = float(cfg.get("probe_noise", 0.05)), b.action_space
        self.probe = ProbeScorer(instrument, k, noise, space.low, space.high, cfg.seed)

    def _make_dis(self, cfg, b, belief) -> None:
        """Run-time DIS (regime=adaptive): scored by the online ensemble (the paper's, Sec. 5.1)
        or by the information about θ under the belief (dis_score=theta; #21)."""
        from epistrap.regime.dis_theta import DISTheta, validate_dis

        r = cfg.regime
        validate_dis(r, belief is not None)
        if str(r.dis_score) == "theta":
            space, max_delay = b.action_space, int(belief.spec.max_delay)
            self.dis_theta = DISTheta(r, space.low, space.high, cfg.seed, max_delay, self.act_dim,
                                      seeds=b.seeds())  # fmt: skip
        else:
            self.dis = DISStep(r, self.kappa, cfg.kappa.name, b.action_space, cfg.seed)

    def _choose(self, obs, act, stepped, post):
        """(executed actions, DIS flags): the agent's, or DIS's where it acts."""
        if self.dis_theta is not None:
            return self.dis_theta.choose(obs, act, post, self.regime.previous, stepped)
        if self.dis is None:
            return act, np.zeros(len(act), dtype=bool)
        regime = self.regime.previous
        if post is not None and str(self.dis_trigger) == "belief":  # unsure -> Transition's DIS
            from epistrap.regime.dis_theta import belief_unsure
            from epistrap.regime.selector import LOW, TRANSITION

            regime = np.where(belief_unsure(post, self.dis_uncertainty), TRANSITION, LOW)
        return self.dis.choose(obs, act, regime, stepped)

    def step(self, t: int, obs: np.ndarray, act: np.ndarray | None = None) -> StepData:
        """Step ``t`` from ``obs``; ``act``: the policy's actions when a shared policy call made
        them (:mod:`epistrap.evaluation.lockstep`), else the runner is called here."""
        part = self.act_and_step(t, obs, act)
        t2 = time.perf_counter()
        kap = self.kappa.step(t, self.batch.onset, obs, part.act, part.env.next_obs,
                              part.stepped, part.belief)  # fmt: skip
        self.timing["kappa_s"] += time.perf_counter() - t2
        return self.complete(part, kap)

    def act_and_step(self, t: int, obs: np.ndarray, act: np.ndarray | None = None) -> HalfStep:
        """Step ``t`` up to κ: the belief, the action (the policy's, or DIS's), the probe, the
        envs' step."""
        b, clock = self.batch, time.perf_counter
        t0 = clock()
        stepped = b.alive.copy()
        post = None
        if self.belief is not None:  # q_t(θ) from o_t and a_{t-1}: before the action at t
            post = self.belief.observe(obs)
            tb = clock()
            self.timing["belief_s"] += tb - t0
            t0 = tb
        if act is None:
            if self.oracle:  # evaluator-only: an RMA teacher reads the true θ (agents/oracle.py)
                self.runner.see_privileged(*b.privileged_inputs())
            act = act_batch(self.runner, obs, self.act_dim)
        act, dis = self._choose(obs, act, stepped, post)
        act = b.shared_actions(act)  # rows another job simulates execute its actions
        if self.belief is not None:
            self.belief.record(act)
        memory = agent_memory(self.runner, b.n)
        t1 = clock()
        probe = None
        if self.probe is not None:  # scored before the ensemble learns from this step
            if self.theta_info is not None:
                self.theta_info.observe(post)
            probe = self.probe.rank(obs, act, stepped)
            if self.theta_info is not None:
                self.theta_info.record(act)
            self.timing["probe_s"] += clock() - t1
            t1 = clock()
        env = b.step(obs, act)
        self.timing["policy_s"] += t1 - t0
        self.timing["env_s"] += clock() - t1
        return HalfStep(t, obs, stepped, act, dis, memory, probe, post, env)

    def complete(self, part: HalfStep, kap: KappaOut, regime=None) -> StepData:
        """The regime of this step's κ, and the step's :class:`StepData`; ``regime``: (codes,
        α, δ) when a call shared with other jobs computed them (lockstep.py)."""
        t, stepped, env = part.t, part.stepped, part.env
        if regime is None:
            regime, alpha_t, delta_t = self.regime.step(kap.kappa, stepped)
        else:
            regime, alpha_t, delta_t = regime
            self.regime.previous = np.where(stepped, regime, self.regime.previous)
        return StepData(
            t=t, onset=self.batch.onset, stepped=stepped, post=stepped & (t >= self.batch.onset),
            obs=part.obs, act=part.act, next_obs=env.next_obs, reward=env.reward, vx=env.vx,
            cost=env.cost, kappa=kap, regime=regime, alpha=alpha_t, delta=delta_t, dis=part.dis,
            memory=part.memory, theta=env.theta, belief=part.belief, probe_rank=part.probe,
        )  # fmt: skip

    def run(self, progress: bool, after_step=None) -> None:
        """Roll every env to its episode's end; ``after_step(t, batch)`` (optional) is called
        after each step, e.g. to render the envs (:mod:`epistrap.clip`)."""
        obs = self.batch.reset()
        bar = progress_bar(total=self.max_t, desc="evaluate", unit="step", disable=not progress,
                   leave=False)  # fmt: skip
        for t in range(self.max_t):
            if not self.batch.alive.any():
                break
            obs = self.observe(self.step(t, obs))
            if after_step is not None and after_step(t, self.batch) is False:
                break
            bar.update(1)
        bar.close()
        self.finish()

    def observe(self, s: StepData) -> np.ndarray:
        """Hand step ``s`` to the metrics and the trace; the next observations."""
        for m in self.metrics:
            m.on_step(s)
        self.trace.on_step(s)
        return s.next_obs

    def finish(self) -> None:
        for m in self.metrics:
            m.finish()

    def episodes(self) -> pd.DataFrame:
        with np.errstate(invalid="ignore", divide="ignore"):
            rows = [
                {k: v for m in self.metrics for k, v in m.row(i).items()}
                for i in range(self.batch.n)
            ]
        return pd.DataFrame(rows)

    def timing_summary(self) -> dict:
        steps = int(self.batch.length.sum())
        tp, te, tk = (self.timing[k] for k in TIMERS)
        out: dict = {"env_steps": steps, "simulated_steps": int(self.batch.simulated),
                     **self.timing,
                     "steps_per_s": steps / max(tp + te + tk, 1e-9),
                     "kappa_overhead_frac": tk / max(tp + te, 1e-9)}  # fmt: skip
        for m in self.metrics:
            out.update(m.summary())
        return out


def policy_agent(actor, deterministic: bool):
    """The protocol agent (:mod:`epistrap.policy.protocol`) the driver steps: ``actor`` itself
    when it is one, else a loaded checkpoint (:class:`~epistrap.policy.load.Policy`) or a bare
    actor module in a :class:`PolicyRunner`, whose ``memory()`` is its recurrent state."""
    from epistrap.policy.load import Policy

    if isinstance(actor, Policy):
        return RunnerAgent.of_policy(actor, deterministic)
    if isinstance(actor, torch.nn.Module):
        return RunnerAgent.of_actor(actor, deterministic)
    set_deterministic(check_agent(actor, "run_conditions"), deterministic)
    return actor


def run_conditions(
    cfg,
    actor,
    *,
    conditions,
    episodes: int,
    estimator=None,
    trace_episodes: int = 0,
    tau_low: float,
    tau_high: float,
    progress: bool = True,
    trained: dict | None = None,
    metrics: list[type[Metric]] | None = None,
    belief=None,
) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """Roll out |conditions| x episodes envs in lockstep. Returns (episodes, trace, timing).
    ``actor``: an epistrap actor module or a protocol agent (docs/protocol.md).
    ``regime=adaptive`` acts on the previous step's regime (:mod:`epistrap.regime.adaptive`).
    ``trained``: the trainer's evaluation data (``lambda``: its λ, logged only; ``alpha_auto``:
    its tuned α under ``alpha_schedule=auto``, logged instead of α(κ)); ``metrics``: the metric
    classes (default :data:`~epistrap.evaluation.metrics.METRICS`). The timing dict also holds
    the metrics' summary keys (``epistemic_gap``). ``belief``: an :class:`epistrap.belief.Belief`
    streamed beside the agent (:mod:`epistrap.evaluation.belief`)."""
    run = Evaluation(cfg, actor, conditions=list(conditions), episodes=int(episodes),
                     estimator=estimator, trace_episodes=int(trace_episodes), tau_low=tau_low,
                     tau_high=tau_high, trained=trained or {},
                     metrics=METRICS if metrics is None else metrics, belief=belief)  # fmt: skip
    run.run(progress)
    return run.episodes(), run.trace.frame(), run.timing_summary()
