"""The command line each study job runs (``python -m MODULE ARGS``), and the submitit
executor of the non-local engines."""

from __future__ import annotations

import json
from pathlib import Path

from epistrap.study.spec import Job
from epistrap.utils import EpistrapError


def job_argv(job: Job, study) -> list[str]:
    """``epistrap.cli`` arguments of ``job`` (select: its own module, see :mod:`.select`)."""
    if job.stage == "train":
        after = job.extra.get("after")  # a continued stage: its parent's checkpoint
        argv = [a.replace("{after}", after) if after else a for a in job.argv]
        argv.append(f"hydra.run.dir={job.dir}")
        if (job.dir / "checkpoint.pt").is_file():  # interrupted or failed: continue from it
            argv.append(f"resume={job.dir / 'checkpoint.pt'}")
        elif after:
            argv.append(f"resume={after}")
        return argv
    if job.stage == "select":
        argv = ["__select__", job.extra["run_dir"], str(job.dir), job.extra["rule"]]
        return argv + ([f"{job.extra['min_r_c1']:g}"] if "min_r_c1" in job.extra else [])
    if job.stage == "sweep":
        return _sweep_argv(job, study)
    return list(job.argv)


def _sweep_argv(job: Job, study) -> list[str]:
    w = job.inputs
    argv = ["multirun", *w["overrides"]]
    if "select" in job.extra:
        chosen = json.loads((job.extra["select"].dir / "selected.json").read_text())
        argv += [f"checkpoint={chosen['checkpoint']}", f"agent_label={job.extra['label']}"]
    elif "checkpoint" in job.extra:
        argv.append(f"checkpoint={job.extra['checkpoint']}")
        if job.extra["label"] != job.extra["checkpoint"]:
            argv.append(f"agent_label={job.extra['label']}")
    else:
        argv.append(f"agent_source={job.extra['agent_source']}")
    if study.launcher != "local":
        argv.append(f"hydra/launcher={study.launcher}")
        argv += [f"hydra.launcher.{o}" for o in study.launcher_overrides]
    return [*argv, "--no-analyze", f"hydra.sweep.dir={job.dir}"]


def submitit_executor(study, folder: Path):
    """submitit's executor for ``study.launcher`` with ``launcher_overrides`` (key=value)."""
    try:
        import submitit
    except ImportError:
        raise EpistrapError(f"launcher={study.launcher}: submitit is not installed "
                            "(pip install hydra-submitit-launcher)") from None  # fmt: skip
    cluster = "local" if study.launcher == "submitit_local" else "slurm"
    ex = submitit.AutoExecutor(folder=str(folder), cluster=cluster)
    params = {}
    for item in study.launcher_overrides:
        key, sep, value = item.partition("=")
        if not sep:
            raise EpistrapError(f"study launcher_overrides: {item!r} is not key=value")
        params[key] = int(value) if value.isdigit() else value
    if params:
        try:
            ex.update_parameters(**params)
        except (ValueError, TypeError) as e:
            raise EpistrapError(f"study launcher_overrides: {str(e).splitlines()[0]}") from None
    return ex
