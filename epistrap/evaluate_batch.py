"""Several configurations evaluated in one process: what a sweep worker of
``hydra/launcher=batched`` (:mod:`epistrap.sweep.batched`) does with its share of the jobs.

Each job is prepared as alone (:func:`epistrap.evaluate.prepare_job`: validation, the agent,
κ pre-training or its cache, the belief); jobs of one checkpoint are rolled out together
(:func:`epistrap.evaluation.lockstep.run_lockstep`: one policy call per step for all their
envs, one κ call for those that share a pre-trained estimator), the rest one by one; every job
writes its own episodes.csv, trace.csv and summary.json (:func:`epistrap.evaluate.write_job`).
A job that fails fails alone: a shared rollout that raises is retried job by job.
"""

from __future__ import annotations

import time
from collections import defaultdict
from pathlib import Path

import torch
from omegaconf import DictConfig

from epistrap.evaluate import PreparedJob, prepare_job, write_job
from epistrap.evaluation import METRICS, Evaluation, run_conditions
from epistrap.evaluation.driver import policy_agent
from epistrap.evaluation.lockstep import SharedPolicy, run_lockstep
from epistrap.policy.load import Policy

Result = dict | BaseException


def evaluate_batch(items: list[tuple[DictConfig, Path]], fuse: bool = True,
                   on_result=None, share_rows: bool = True) -> list[Result]:  # fmt: skip
    """Evaluate each (cfg, run_dir); per item its summary, or the exception it failed with.
    ``fuse=False``: one rollout per job (bit for bit the lone ``epistrap evaluate``);
    ``share_rows``: in a fused rollout, episodes that several jobs simulate alike (the same
    env, condition halves and episode seed) are simulated once (lockstep.share_rows);
    ``on_result(i, result)``: called as soon as item i is written (or has failed)."""
    results: list[Result | None] = [None] * len(items)

    def done(i: int, result: Result) -> None:
        results[i] = result
        if on_result is not None:
            on_result(i, result)

    kappa_memo: dict = {}  # jobs with one κ cache key get one estimator object: a shared call
    prepared = []
    for i, (cfg, run_dir) in enumerate(items):
        t0 = time.perf_counter()
        try:
            job = prepare_job(cfg, run_dir, kappa_memo=kappa_memo)
        except (Exception, SystemExit) as exc:  # noqa: BLE001 - this job's failure alone
            done(i, exc)
            continue
        prepared.append((i, job, time.perf_counter() - t0))
    for group in _groups(prepared, fuse):
        _roll_out_and_write(group, done, share_rows)
    return results  # type: ignore[return-value]


def _groups(prepared: list, fuse: bool) -> list[list]:
    """Jobs that may share a rollout: one checkpoint (each job loads it itself, as alone: the
    load draws from torch's RNG, which κ's cache key and what follows read), obs size and
    greedy/sampled actions. Protocol agents (``agent_source=``) roll out alone."""
    groups: dict = defaultdict(list)
    for item in prepared:
        job: PreparedJob = item[1]
        loaded = job.agent.loaded
        if not fuse or not isinstance(job.agent.policy, Policy):
            groups[("alone", item[0])].append(item)
        else:
            key = (str(loaded.source), str(loaded.cache_key), job.obs_dim,
                   bool(job.cfg.deterministic))  # fmt: skip
            groups[key].append(item)
    return list(groups.values())


def _roll_out_and_write(group: list, done, share: bool) -> None:
    """Roll the group out together and write each job (``done(i, result)``); a failure is
    retried job by job, so it stays the failing job's."""
    t0 = time.perf_counter()
    try:
        outs = _roll_out([job for _, job, _ in group], share)
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - find the job that fails: each alone
        if len(group) == 1:
            done(group[0][0], exc)
        else:
            for item in group:
                _roll_out_and_write([item], done, share)
        return
    rollout_s = time.perf_counter() - t0
    steps = [max(int(o[2]["env_steps"]), 1) for o in outs]
    for (i, job, prep_s), out, n in zip(group, outs, steps, strict=True):
        own_s = prep_s + rollout_s * n / sum(steps)  # its env steps' share of the rollout
        try:
            done(i, write_job(job, *out, wall_s=own_s)[0])
        except (Exception, SystemExit) as exc:  # noqa: BLE001
            done(i, exc)


def _roll_out(jobs: list[PreparedJob], share: bool) -> list[tuple]:
    """(episodes, trace, timing) per job: one lockstep rollout, or run_conditions when alone."""
    if len(jobs) == 1:
        job = jobs[0]
        torch.set_rng_state(job.rng_state)  # other jobs were prepared since
        return [run_conditions(job.cfg, job.agent.policy, progress=False, **job.run_kwargs())]
    first = jobs[0]
    shared = SharedPolicy(policy_agent(first.agent.policy, bool(first.cfg.deterministic)))
    evals = []
    for job in jobs:
        torch.set_rng_state(job.rng_state)  # each job's envs and parts built as a lone run would
        evals.append(Evaluation(job.cfg, job.agent.policy, metrics=METRICS,
                                runner=shared.view(), **job.run_kwargs()))  # fmt: skip
    run_lockstep(evals, shared, share=share)
    return [(ev.episodes(), ev.trace.frame(), ev.timing_summary()) for ev in evals]
