"""``hydra/launcher=batched`` (the default launcher of ``epistrap multirun``): a sweep toward its
machine's floor (issue #24).

The joblib launcher runs each job as Hydra's ``run_job`` of ``epistrap evaluate``: a job pays
its composition, its own envs and one policy call per step for its 32 envs. Here the jobs are
ordered so that jobs differing only in their stressor are adjacent (:func:`fusion_order`), cut
into chunks of about ``batch_jobs`` (rounds of ``n_jobs`` chunks, the last round halved so the
workers finish together: :func:`chunks`), and each chunk goes to a long-lived worker (joblib's
loky pool: the imports are paid once per worker). A worker passes each job of its chunk through
Hydra's ``run_job`` as usual — the same job dir, ``.hydra/`` files, skip-if-complete and per-job
lock — but the evaluate task only *collects* it
(:func:`epistrap.sweep.task.deferred_jobs`); the chunk is then evaluated by
:func:`epistrap.evaluate_batch.evaluate_batch` (jobs of one checkpoint stepped in lockstep: one
policy call per step, one κ and regime call for those that share a pre-trained estimator;
episodes several jobs simulate alike, such as C1 in every job of one seed, simulated once:
``hydra.launcher.share_rows``) and every job writes its own files.
A task other than ``epistrap evaluate`` (e.g. ``epistrap train --multirun``) runs job by job.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Sequence
from pathlib import Path

from hydra.core.hydra_config import HydraConfig
from hydra.core.singleton import Singleton
from hydra.core.utils import JobReturn, configure_log, filter_overrides, run_job, setup_globals
from omegaconf import open_dict

log = logging.getLogger(__name__)


def chunks(n_items: int, n_workers: int, batch_jobs: int) -> list[range]:
    """Contiguous index ranges, in order: rounds of ``n_workers`` chunks of at most
    ``batch_jobs`` items (sizes differ by at most one), the last round's chunks halved so
    that the workers run out of work at nearly the same time (the pool hands each free worker
    the next chunk)."""
    if n_items <= 0:
        return []
    workers, batch = max(n_workers, 1), max(batch_jobs, 1)
    rounds = math.ceil(n_items / (workers * batch))
    n_chunks = min(n_items, workers * rounds)
    size, extra = divmod(n_items, n_chunks)
    out, start = [], 0
    for k in range(n_chunks):
        stop = start + size + (1 if k < extra else 0)
        out.append(range(start, stop))
        start = stop
    if workers > 1 and n_chunks >= workers:
        last = out[-workers:]
        out = out[:-workers] + [h for r in last for h in _halves(r)]
    return out


def _halves(r: range) -> list[range]:
    mid = r.start + (len(r) + 1) // 2
    return [range(r.start, mid), range(mid, r.stop)] if len(r) > 1 else [r]


#: override keys that only change a job's stressor: jobs differing in these alone share an
#: agent and a pre-trained κ, so a chunk of them shares the policy *and* the κ call
STRESSOR_KEYS = ("stressor", "observation", "dynamics")


def fusion_order(job_overrides: Sequence[Sequence[str]]) -> list[int]:
    """Job indices ordered so that jobs equal but for their stressor are adjacent (stable: the
    sweep's order within a group). Each job still writes its own dir (``hydra.job.num``)."""

    def rest(i: int) -> list[str]:
        return [o for o in job_overrides[i]
                if o.lstrip("+~").split("=", 1)[0] not in STRESSOR_KEYS]  # fmt: skip

    return sorted(range(len(job_overrides)), key=rest)


def _workers(n_jobs: int) -> int:
    return max(1, os.cpu_count() or 1) if n_jobs < 0 else max(1, int(n_jobs))


def launch(launcher, job_overrides: Sequence[Sequence[str]], initial_job_idx: int) -> list:
    """Hydra's ``Launcher.launch``: every job's JobReturn, in the order of ``job_overrides``."""
    setup_globals()
    config = launcher.config
    configure_log(config.hydra.hydra_logging, config.hydra.verbose)
    Path(str(config.hydra.sweep.dir)).mkdir(parents=True, exist_ok=True)
    workers = _workers(launcher.n_jobs)
    parts = chunks(len(job_overrides), workers, launcher.batch_jobs)
    log.info(f"batched launcher: {len(job_overrides)} jobs in {len(parts)} chunks on "
             f"{workers} worker(s)")  # fmt: skip
    for idx, overrides in enumerate(job_overrides):
        log.info(f"\t#{initial_job_idx + idx} : {' '.join(filter_overrides(overrides))}")
    order = fusion_order(job_overrides)
    tasks = [
        [(initial_job_idx + order[k], list(job_overrides[order[k]])) for k in part]
        for part in parts
    ]
    args = (launcher.hydra_context, config, launcher.task_function, Singleton.get_state(),
            bool(launcher.fuse), bool(launcher.share_rows))  # fmt: skip
    if workers == 1 or len(tasks) <= 1:
        results = [run_chunk(t, *args) for t in tasks]
    else:
        results = _parallel(tasks, args, workers)
    by_index = {idx: r for task, rets in zip(tasks, results, strict=True)
                for (idx, _), r in zip(task, rets, strict=True)}  # fmt: skip
    return [by_index[initial_job_idx + i] for i in range(len(job_overrides))]


class _Stopped(Exception):
    """Raised in the launcher's process by a SIGTERM / SIGINT while its workers run."""


def _parallel(tasks, args, workers: int) -> list:
    """The chunks on joblib's loky workers. A SIGTERM or SIGINT to this process stops the
    sweep and ends every worker before it returns (loky's workers outlive their parent
    otherwise, running their queued jobs): complete jobs stay complete, the ones being
    evaluated have no summary.json and run again on the rerun."""
    import signal

    from joblib import Parallel, delayed

    def stop(signum, _frame):
        raise _Stopped(signum)

    old = {sig: signal.signal(sig, stop) for sig in (signal.SIGTERM, signal.SIGINT)}
    try:
        return Parallel(n_jobs=workers, backend="loky", batch_size=1)(
            delayed(run_chunk)(t, *args) for t in tasks
        )
    except _Stopped as e:
        from joblib.externals.loky import get_reusable_executor

        get_reusable_executor().shutdown(wait=True, kill_workers=True)
        # SystemExit passes through Hydra (no traceback); `epistrap multirun` reports the sweep
        raise SystemExit(128 + int(e.args[0])) from None
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


def run_chunk(jobs, hydra_context, config, task_function, singleton_state, fuse,
              share_rows=True) -> list:  # fmt: skip
    """In a worker: each job through ``run_job`` (the evaluate task collects it), then the
    collected ones evaluated together."""
    from epistrap.sweep.task import deferred_jobs, run_pending

    setup_globals()
    Singleton.set_state(singleton_state)
    rets: list[JobReturn] = []
    with deferred_jobs() as pending:
        for idx, overrides in jobs:
            sweep_config = hydra_context.config_loader.load_sweep_config(config, overrides)
            with open_dict(sweep_config):
                sweep_config.hydra.job.id = f"{sweep_config.hydra.job.name}_{idx}"
                sweep_config.hydra.job.num = idx
            HydraConfig.instance().set_config(sweep_config)
            rets.append(run_job(hydra_context=hydra_context, config=sweep_config,
                                task_function=task_function, job_dir_key="hydra.sweep.dir",
                                job_subdir_key="hydra.sweep.subdir"))  # fmt: skip
        summaries = run_pending(pending, fuse=fuse, share_rows=share_rows)
    for ret in rets:  # the collected jobs' placeholders -> their summaries
        out = summaries.get(str(ret.hydra_cfg.hydra.runtime.output_dir)) if ret.hydra_cfg else None
        if out is not None:
            ret.return_value = out
    return rets
