"""Each study job's own record, ``JOB/study_job.json``: its key, status (``done`` / ``failed`` /
``interrupted``), one-line reason, seconds, and when it ran; and the status a job has now, read
from that record, its lock and the job's own outputs — never from a launcher's word (a submitit
or SLURM job that "completed" but whose summary.json says failed is failed)."""

from __future__ import annotations

import json
import time
from pathlib import Path

from epistrap.study.spec import Job
from epistrap.sweep.lock import JobLock
from epistrap.utils import atomic_write_text

STATE_FILE = "study_job.json"


def read_state(job: Job) -> dict:
    try:
        return json.loads((job.dir / STATE_FILE).read_text())
    except (OSError, ValueError):
        return {}


def write_state(job: Job, status: str, seconds: float, reason: str = "", **extra) -> None:
    job.dir.mkdir(parents=True, exist_ok=True)
    record = {"job": job.id, "key": job.key, "status": status, "reason": reason,
              "seconds": round(float(seconds), 1),
              "ended": time.strftime("%Y-%m-%dT%H:%M:%S"), **extra}  # fmt: skip
    atomic_write_text(job.dir / STATE_FILE, json.dumps(record, indent=2) + "\n")


def locked_elsewhere(job: Job) -> bool:
    """Whether another process holds this job's lock (it is running there now)."""
    return JobLock.held_elsewhere(job.dir)


def outputs_ok(job: Job) -> tuple[bool, str]:
    """Whether the job's own outputs say it completed (and why not)."""
    if job.stage == "train":
        try:
            s = json.loads((job.dir / "summary.json").read_text())
        except (OSError, ValueError):
            return False, "no summary.json"
        return s.get("status") == "ok", f"summary.json status {s.get('status')!r}"
    if job.stage == "select":
        return (job.dir / "selected.json").is_file(), "no selected.json"
    if job.stage == "sweep":
        from epistrap.study.sweeps import sweep_counts

        done, failed, total = sweep_counts(job.dir)
        ok = total > 0 and done == total
        return ok, f"{done} of {total} jobs complete, {failed} failed"
    return (job.dir / "report.html").is_file(), "no report.html"


def status(job: Job) -> tuple[str, str]:
    """(status, reason) now: done | running | failed | interrupted | stale (done with another
    key: its inputs changed) | pending."""
    if locked_elsewhere(job):
        return "running", "in another process"
    st = read_state(job)
    if not st:
        return "pending", ""
    if st.get("key") != job.key:
        return "stale", "inputs changed since it ran"
    if st.get("status") == "done":
        ok, why = outputs_ok(job)
        return ("done", "") if ok else ("failed", f"recorded done, but {why}")
    return st.get("status", "pending"), st.get("reason", "")


def unfinished_run(checkpoint: str | Path) -> str:
    """Why a study's ``checkpoints`` entry may not be its run's last word ("" when it is, or when
    it is no training run's: a file without train_log.csv beside it). A run still training (or
    killed) has written checkpoint.pt after its last summary.json: a sweep of it evaluates the
    frames it holds now, and a rerun of the study will not redo the sweep when it moves on."""
    ckpt = Path(checkpoint)
    run, summary = ckpt.parent, ckpt.parent / "summary.json"
    if not ckpt.is_file() or not (run / "train_log.csv").is_file():
        return ""
    if not summary.is_file():
        return "its run has written no summary.json (still training, or stopped)"
    if summary.stat().st_mtime < ckpt.stat().st_mtime:
        return "checkpoint.pt is newer than its run's summary.json (still training, or stopped)"
    try:
        st = json.loads(summary.read_text()).get("status")
    except (OSError, ValueError):
        return "its run's summary.json is unreadable"
    return "" if st == "ok" else f"its run's summary.json says {st!r}"
