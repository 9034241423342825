"""Job side of a sweep: completeness, failed summaries, progress lines, the end report
(see :mod:`epistrap.sweep`)."""

from __future__ import annotations

import json
import os
import re
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from epistrap.utils import EpistrapError, atomic_write_text
from epistrap.utils.jobdirs import find_job_dirs as _find_job_dirs
from epistrap.utils.jobdirs import hydra_overrides

TOTAL_ENV = "EPISTRAP_SWEEP_TOTAL"
START_ENV = "EPISTRAP_SWEEP_START"
DEFAULT_SWEEP = "paper"
#: task overrides that do not change a job's results (ignored when deciding "complete")
NEUTRAL_KEYS = {"progress"}
_SAFE_VALUE = re.compile(r"^[\w./+@:-]+$")


# ------------------------------------------------------------------------- job side


def one_line(exc: BaseException | str, limit: int = 300, join: bool = False) -> str:
    """A one-line message: EpistrapError's own text, else ``Type: first line`` (``join``: all
    lines joined by "; ")."""
    if isinstance(exc, BaseException):
        text = str(exc).strip()
        lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
        first = lines[0] if lines else ""
        if not isinstance(exc, EpistrapError):
            first = f"{type(exc).__name__}: {first}" if first else type(exc).__name__
    else:
        lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
        first = ("; ".join(lines) if join else lines[0]) if lines else ""
    return first if len(first) <= limit else first[: limit - 3] + "..."


def read_summary(run_dir: Path) -> dict | None:
    try:
        data = json.loads((Path(run_dir) / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def _comparable(overrides) -> list[str]:
    out = []
    for ov in overrides or []:
        key = str(ov).split("=", 1)[0].lstrip("+~")
        if key not in NEUTRAL_KEYS:
            out.append(str(ov))
    return out


def is_complete(run_dir: Path, overrides: list[str]) -> bool:
    """summary.json ok + episodes.csv present + ran with these task overrides."""
    summary = read_summary(run_dir)
    if not summary or str(summary.get("status", "")).lower() != "ok":
        return False
    if not (Path(run_dir) / "episodes.csv").is_file():
        return False
    return _comparable(summary.get("overrides")) == _comparable(overrides)


def _dump(summary: dict) -> str:
    return json.dumps(summary, indent=2, default=float)


def record_overrides(run_dir: Path, summary: dict, overrides: list[str]) -> dict:
    """Add the job's task overrides to its (ok) summary.json, atomically."""
    if summary.get("overrides") != list(overrides):
        summary = {**summary, "overrides": list(overrides)}
        atomic_write_text(Path(run_dir) / "summary.json", _dump(summary))
    return summary


def job_fields(cfg) -> dict[str, Any]:
    """What a failed summary.json can still say about its configuration (each field best effort)."""
    from epistrap.envs import configuration_id, half_names

    out: dict[str, Any] = {}

    def put(key, fn):
        try:
            out[key] = fn()
        except Exception:  # a broken config only loses this field
            out[key] = None

    put("configuration_id", lambda: configuration_id(cfg))
    put("env", lambda: str(cfg.env.name))
    put("observation_stressor", lambda: half_names(cfg.stressor, cfg.env)[0])
    put("dynamics_stressor", lambda: half_names(cfg.stressor, cfg.env)[1])
    put("seed", lambda: int(cfg.seed))
    put("onset", lambda: int(cfg.stressor.onset) if cfg.stressor is not None else 0)
    put("checkpoint", lambda: None if cfg.checkpoint is None else str(cfg.checkpoint))
    put("agent_source", lambda: None if cfg.get("agent_source") is None else str(cfg.agent_source))
    put("suite", lambda: str(cfg.get("suite") or "none"))
    return out


def write_failed(run_dir: Path, cfg, exc: BaseException, overrides: list[str]) -> dict:
    """``summary.json`` with ``status: failed`` and a one-line error (atomic); the traceback of
    an unexpected error goes to ``error.txt`` beside it."""
    run_dir = Path(run_dir)
    summary = {
        "status": "failed",
        "error": one_line(exc),
        **job_fields(cfg),
        "overrides": list(overrides),
    }
    if not isinstance(exc, EpistrapError):
        tb = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
        atomic_write_text(run_dir / "error.txt", tb)
        summary["traceback"] = "error.txt"
    atomic_write_text(run_dir / "summary.json", _dump(summary))
    return summary


def find_job_dirs(sweep_dir: Path) -> list[Path]:
    """Dirs holding ``.hydra/`` under ``sweep_dir`` (not the sweep dir itself nor
    ``analysis/``)."""
    return _find_job_dirs(sweep_dir, include_root=False)


def _started_at(job: Path) -> float:
    try:
        return (job / ".hydra" / "overrides.yaml").stat().st_mtime
    except OSError:
        return 0.0


def count_done(sweep_dir: Path, since: float | None = None) -> int:
    """Job dirs with a summary.json (only those started at/after ``since`` when given)."""
    n = 0
    for job in find_job_dirs(sweep_dir):
        if since is not None and _started_at(job) < since:
            continue
        n += (job / "summary.json").is_file()
    return n


def progress_line(sweep_dir: Path, cid: str, status: str) -> str:
    total = os.environ.get(TOTAL_ENV) or "?"
    since = os.environ.get(START_ENV)
    try:
        since_f = float(since) - 1.0 if since else None
    except ValueError:
        since_f = None
    return f"[{count_done(sweep_dir, since_f)}/{total} done] {cid} {status}"


class ProgressWatcher:
    """Parent-side progress for launchers whose jobs print elsewhere (submitit: the jobs' stdout
    goes to ``.submitit/*/..._log.out``): polls the sweep dir and prints
    ``[k/N done] <configuration_id> <status>`` for each job that wrote its summary.json."""

    def __init__(
        self, sweep_dir: Path, total: int | None, since: float, interval: float = 2.0, out=None
    ):
        import sys
        import threading

        self.sweep_dir, self.total, self.since, self.interval = (
            Path(sweep_dir),
            total,
            since,
            interval,
        )
        self.out = out or sys.stdout
        self.seen: set = set()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def poll(self) -> None:
        if not self.sweep_dir.is_dir():
            return
        done = [s for s in job_statuses(self.sweep_dir, self.since) if s.status != "missing"]
        for s in done:
            if s.job in self.seen:
                continue
            self.seen.add(s.job)
            status = {"skipped": "skip (complete)", "failed": f"failed: {s.error}"}.get(
                s.status, s.status
            )
            total = "?" if self.total is None else self.total
            print(
                f"[{len(self.seen)}/{total} done] {s.configuration_id or s.job} {status}",
                file=self.out,
                flush=True,
            )

    def _run(self) -> None:
        while not self._stop.wait(self.interval):
            try:
                self.poll()
            except Exception:  # progress is best effort; never break the sweep
                pass

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()
        try:
            self.poll()
        except Exception:
            pass
        return False


# ------------------------------------------------------------------------- report


@dataclass
class JobStatus:
    job: str  # relative to the sweep dir
    status: str  # ok | skipped | failed | missing
    configuration_id: str = ""
    error: str = ""
    overrides: list[str] = field(default_factory=list)
    #: env steps the job wrote and simulated itself (summary.json timing; 0 if not recorded)
    env_steps: int = 0
    simulated_steps: int = 0


def stale_job_dirs(sweep_dir: Path, since: float) -> int:
    """Job dirs under ``sweep_dir`` that this sweep did not touch (left by an earlier grid)."""
    return sum(_started_at(job) < since - 1.0 for job in find_job_dirs(sweep_dir))


def job_statuses(sweep_dir: Path, since: float | None = None) -> list[JobStatus]:
    """Status of each job dir started at/after ``since`` (every job dir when None)."""
    sweep_dir = Path(sweep_dir)
    out = []
    for job in find_job_dirs(sweep_dir):
        if since is not None and _started_at(job) < since - 1.0:
            continue
        rel = job.relative_to(sweep_dir).as_posix()
        summary = read_summary(job)
        if summary is None:
            why = (
                "summary.json unreadable"
                if (job / "summary.json").exists()
                else "no summary.json (job did not finish: killed, timed out or still running)"
            )
            out.append(JobStatus(rel, "missing", "", why, hydra_overrides(job)))
            continue
        cid = str(summary.get("configuration_id") or "")
        ovs = list(summary.get("overrides") or hydra_overrides(job))
        if str(summary.get("status", "")).lower() == "ok":
            try:
                old = since is not None and (job / "summary.json").stat().st_mtime < since
            except OSError:
                old = False
            timing = summary.get("timing") or {}
            steps = int(timing.get("env_steps", 0) or 0)
            sim = int(timing.get("simulated_steps", steps) or 0)
            out.append(JobStatus(rel, "skipped" if old else "ok", cid, "", ovs, steps, sim))
        else:
            out.append(
                JobStatus(
                    rel,
                    "failed",
                    cid,
                    str(summary.get("error") or f"status {summary.get('status')!r}"),
                    ovs,
                )
            )
    return out


def report(
    sweep_dir: str,
    statuses: list[JobStatus],
    total: int | None,
    max_failed: int = 20,
    stale: int = 0,
) -> tuple:
    """(text, n_bad): the end-of-sweep lines ``epistrap multirun`` prints."""
    n = {k: sum(s.status == k for s in statuses) for k in ("ok", "skipped", "failed", "missing")}
    not_started = max(0, (total or 0) - len(statuses))
    complete = n["ok"] + n["skipped"]
    bad = n["failed"] + n["missing"] + not_started
    lines = [
        f"epistrap multirun: sweep dir {sweep_dir}",
        f"  {total if total is not None else len(statuses)} jobs: {complete} complete "
        f"({n['ok']} ran now, {n['skipped']} skipped as already complete), "
        f"{n['failed']} failed, {n['missing'] + not_started} missing",
    ]
    ran = [s for s in statuses if s.status == "ok"]
    written, simulated = sum(s.env_steps for s in ran), sum(s.simulated_steps for s in ran)
    if written and simulated < written:  # hydra.launcher.share_rows took some episodes' steps
        lines.append(
            f"  env steps: {simulated:,} simulated of {written:,} written "
            f"({simulated / written:.0%}; episodes shared between jobs, hydra.launcher.share_rows)"
        )
    failed = [s for s in statuses if s.status in ("failed", "missing")]
    if failed:
        lines.append("  failed / missing jobs (rerun the same command to retry only these):")
        for s in failed[:max_failed]:
            lines.append(f"    {s.job}: {s.configuration_id or '?'}: {s.error}")
            if s.overrides:
                lines.append(f"      overrides: {' '.join(s.overrides)}")
        if len(failed) > max_failed:
            lines.append(
                f"    ... and {len(failed) - max_failed} more (see {sweep_dir}/*/summary.json)"
            )
    if not_started:
        lines.append(f"  {not_started} job(s) never started (launcher stopped early?)")
    if stale:
        lines.append(
            f"  note: {stale} other job dir(s) in this sweep dir are from an earlier, "
            "different grid; `epistrap analyze` reads them too"
        )
    lines.append(f"  re-analyse or combine sweeps: epistrap analyze {sweep_dir}")
    return "\n".join(lines), bad
