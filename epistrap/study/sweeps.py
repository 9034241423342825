"""What a study reads of an ``epistrap multirun`` dir: its jobs' own summaries."""

from __future__ import annotations

from pathlib import Path

from epistrap.sweep.jobs import find_job_dirs, read_summary


def sweep_counts(sweep_dir: Path) -> tuple[int, int, int]:
    """(complete, failed, job dirs) by each job's summary.json."""
    jobs = find_job_dirs(Path(sweep_dir)) if Path(sweep_dir).is_dir() else []
    statuses = [str((read_summary(j) or {}).get("status", "")).lower() for j in jobs]
    return statuses.count("ok"), statuses.count("failed"), len(jobs)


def first_failure(sweep_dir: Path) -> str:
    """The first failed job's one-line error, or ''."""
    for j in find_job_dirs(Path(sweep_dir)) if Path(sweep_dir).is_dir() else []:
        s = read_summary(j) or {}
        if str(s.get("status", "")).lower() == "failed":
            err = str(s.get("error", "")).strip().splitlines()
            return f"{j.name}: {err[-1] if err else 'failed'}"
    return ""
