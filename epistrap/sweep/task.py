"""The evaluate task: one configuration under C1-C4, what ``epistrap evaluate`` runs and the
task of every ``epistrap multirun`` job (skip-if-complete, the job lock, a failed job's summary;
a batched worker collects its jobs with :func:`deferred_jobs` and evaluates them together with
:func:`run_pending`). The rest of the sweep plumbing — job count, the end report — is the rest of
:mod:`epistrap.sweep`."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

#: the jobs a ``hydra/launcher=batched`` worker collects instead of running (None: run them)
_DEFERRED: list | None = None


def _is_multirun() -> bool:
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    try:
        return HydraConfig.get().mode == RunMode.MULTIRUN
    except ValueError:  # not under Hydra (called from Python)
        return False


def _task_overrides() -> list:
    from hydra.core.hydra_config import HydraConfig

    try:
        return [str(o) for o in HydraConfig.get().overrides.task]
    except ValueError:
        return []


def _sweep_dir(run_dir: Path) -> Path:
    from hydra.core.hydra_config import HydraConfig

    try:
        return Path(HydraConfig.get().sweep.dir)
    except Exception:
        return Path(run_dir).parent


def run_evaluate(cfg, run_dir):
    """One configuration under C1-C4. Skips a job dir that is already complete with the same
    overrides, or (multirun) that another process holds (:class:`epistrap.sweep.lock.JobLock`:
    two sweeps into one dir share the work). Multirun: any error becomes ``summary.json``
    ``status: failed`` and the job returns normally, so the other jobs go on. Single run:
    EpistrapError propagates (one line), an unexpected error is recorded in a failed
    ``summary.json`` and re-raised."""
    import warnings

    warnings.filterwarnings("ignore")
    from epistrap import sweep
    from epistrap.sweep.lock import JobLock

    run_dir = Path(run_dir)
    multirun = _is_multirun()
    overrides = _task_overrides()

    # read now: a batched worker prints a job's progress after Hydra has moved on to other jobs
    sweep_dir = _sweep_dir(run_dir) if multirun else None

    def progress(cid, status):
        if sweep_dir is not None:
            print(sweep.progress_line(sweep_dir, cid, status), flush=True)

    if sweep.is_complete(run_dir, overrides):
        return _skip_complete(run_dir, multirun, progress)
    if not multirun:
        return _run_job(cfg, run_dir, overrides, multirun, progress)
    lock = JobLock(run_dir)
    if not lock.__enter__():
        progress(run_dir.name, "skip (another process is running it)")
        return {"status": "busy"}
    try:
        if sweep.is_complete(run_dir, overrides):  # finished while we waited for the lock
            return _skip_complete(run_dir, multirun, progress)
        if _DEFERRED is not None:  # a batched worker: run_pending evaluates it, releases the lock
            _DEFERRED.append(PendingJob(cfg, run_dir, list(overrides), progress, lock))
            lock = None
            return {"status": "pending"}
        return _run_job(cfg, run_dir, overrides, multirun, progress)
    finally:
        if lock is not None:
            lock.__exit__()


def _skip_complete(run_dir: Path, multirun: bool, progress) -> dict:
    from epistrap import sweep

    summary = sweep.read_summary(run_dir)
    if multirun:
        progress(summary.get("configuration_id", "?"), "skip (complete)")
    else:
        print(
            f"epistrap evaluate: {summary.get('configuration_id', '?')}: skip (complete), "
            f"{run_dir} already holds it",
            flush=True,
        )
    return summary


def _clear_stale(run_dir: Path) -> None:
    for name in ("summary.json", "error.txt"):  # another configuration's or a failed try's
        stale = run_dir / name
        if stale.exists():
            stale.unlink()


@dataclass
class PendingJob:
    """A job collected by a batched worker: evaluated later, together with others."""

    cfg: object
    run_dir: Path
    overrides: list
    progress: object
    lock: object


@contextmanager
def deferred_jobs() -> Iterator[list]:
    """``with deferred_jobs() as pending:`` multirun evaluate tasks collect their jobs into
    ``pending`` instead of running; locks left held are released on the way out."""
    global _DEFERRED
    _DEFERRED = pending = []
    try:
        yield pending
    finally:
        _DEFERRED = None
        for job in pending:
            job.lock.__exit__()


def run_pending(pending: list, fuse: bool = True, share_rows: bool = True) -> dict[str, dict]:
    """Evaluate the collected jobs together (:func:`epistrap.evaluate_batch.evaluate_batch`);
    as each is written it gets its recorded overrides (or its failed summary), its progress
    line and its lock released, as a lone job would. Returns {run dir: summary}."""
    from epistrap.evaluate_batch import evaluate_batch

    for job in pending:
        _clear_stale(job.run_dir)
    out: dict[str, dict] = {}

    def finished(i: int, result) -> None:
        job = pending[i]
        out[str(job.run_dir)] = _record(job, result)
        job.lock.__exit__()

    evaluate_batch([(job.cfg, job.run_dir) for job in pending], fuse=fuse, on_result=finished,
                   share_rows=share_rows)  # fmt: skip
    return out


def _record(job: PendingJob, result) -> dict:
    from epistrap import sweep

    if isinstance(result, BaseException):
        try:
            summary = sweep.write_failed(job.run_dir, job.cfg, result, job.overrides)
        except Exception:  # noqa: BLE001 - the end report lists it as missing
            summary = {"status": "failed", "error": sweep.one_line(result)}
        job.progress(summary.get("configuration_id") or "?", f"failed: {summary['error']}")
        return summary
    summary = sweep.record_overrides(job.run_dir, result, job.overrides)
    job.progress(summary.get("configuration_id", "?"), "ok")
    return summary


def _run_job(cfg, run_dir: Path, overrides, multirun: bool, progress) -> dict:
    from epistrap import sweep
    from epistrap.utils import EpistrapError

    _clear_stale(run_dir)
    try:
        from epistrap.evaluate import evaluate

        summary = evaluate(cfg, run_dir)
        summary = sweep.record_overrides(run_dir, summary, overrides)
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - a sweep job must never take the others down
        if not multirun and isinstance(exc, (EpistrapError, SystemExit)):
            raise
        try:
            failed = sweep.write_failed(run_dir, cfg, exc, overrides)
        except Exception:  # cannot even write: the end report lists the job as missing
            failed = {"status": "failed", "error": sweep.one_line(exc)}
        if not multirun:
            raise
        progress(failed.get("configuration_id") or "?", f"failed: {failed['error']}")
        return failed
    if multirun:
        progress(summary.get("configuration_id", "?"), "ok")
    else:
        from epistrap.evaluate import print_summary

        print_summary(summary, run_dir)
    return summary
