"""``epistrap study``: a declared study (``conf/study/NAME.yaml``) run as one command — train
seeds, select their checkpoints, sweep every agent over the study's grids and suites, analyse —
resumable, on this machine or through submitit / SLURM (#37).

:mod:`~epistrap.study.spec` reads the file and expands the stage graph, :mod:`.runner` runs it,
:mod:`.state` keeps each job's record and reads its true status, :mod:`.commands` builds each
job's command line, :mod:`.select` is the select stage.
"""

from epistrap.study.spec import STAGES, Job, expand, load_study

__all__ = ["STAGES", "Job", "expand", "load_study", "status_table"]


def status_table(jobs) -> list[dict]:
    """One row per job: stage, job, status, seconds, reason."""
    from epistrap.study.state import read_state, status

    rows = []
    for job in jobs:
        st, why = status(job)
        rec = read_state(job)
        rows.append({"stage": job.stage, "job": job.name, "status": st,
                     "seconds": rec.get("seconds") if rec.get("key") == job.key else None,
                     "reason": why})  # fmt: skip
    return rows
