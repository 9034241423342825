"""Sweep plumbing behind ``epistrap multirun`` and every evaluate job of a sweep.

Planning (parent process, before Hydra starts): :func:`plan` turns ``epistrap multirun`` argv
into the ``epistrap evaluate --multirun`` argv, resolves ``hydra.sweep.dir`` once (its
``${now:}`` included, so a rerun can name the same dir) and counts the jobs exactly as Hydra's
BasicSweeper will (the sweep's ``hydra.sweeper.params``, then the command line: a command-line
key replaces the same key of the sweep, so ``+observation=mask1,mask2`` narrows that axis).

Job side (each evaluate job): a job is *complete* when its ``summary.json`` says
``status: ok``, its ``episodes.csv`` exists and the summary's ``overrides`` (the task overrides
the job ran with, recorded by :func:`record_overrides`) equal the job's current ones; a rerun
skips complete jobs. Hydra rewrites ``.hydra/overrides.yaml`` before the task starts, so the
record of what *ran* lives in ``summary.json``.

Reporting (parent, after Hydra returns): :func:`job_statuses` reads the job dirs that this
sweep touched (Hydra rewrites each job's ``.hydra/`` at job start) and tells complete / skipped
(summary older than the start of this sweep) / failed / missing.
"""

from epistrap.sweep.jobs import (
    DEFAULT_SWEEP,
    NEUTRAL_KEYS,
    START_ENV,
    TOTAL_ENV,
    JobStatus,
    ProgressWatcher,
    count_done,
    find_job_dirs,
    is_complete,
    job_fields,
    job_statuses,
    one_line,
    progress_line,
    read_summary,
    record_overrides,
    report,
    stale_job_dirs,
    write_failed,
)
from epistrap.sweep.plan import Plan, plan, sweep_options

__all__ = [
    "DEFAULT_SWEEP",
    "NEUTRAL_KEYS",
    "START_ENV",
    "TOTAL_ENV",
    "JobStatus",
    "Plan",
    "ProgressWatcher",
    "count_done",
    "find_job_dirs",
    "is_complete",
    "job_fields",
    "job_statuses",
    "one_line",
    "plan",
    "progress_line",
    "read_summary",
    "record_overrides",
    "report",
    "stale_job_dirs",
    "sweep_options",
    "write_failed",
]
