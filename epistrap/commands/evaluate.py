"""``epistrap evaluate [overrides]``: one configuration under C1-C4; also the task of every
``epistrap multirun`` job (the sweep plumbing — job count, skip-if-complete, failed summaries,
the end report — lives in :mod:`epistrap.sweep`)."""

from __future__ import annotations

from pathlib import Path

from epistrap.hydra_app import run_hydra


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

    def progress(cid, status):
        if multirun:
            print(sweep.progress_line(_sweep_dir(run_dir), cid, status), flush=True)

    if sweep.is_complete(run_dir, overrides):
        return _skip_complete(run_dir, multirun, progress)
    if not multirun:
        return _run_job(cfg, run_dir, overrides, multirun, progress)
    with JobLock(run_dir) as held:
        if not held:
            progress(run_dir.name, "skip (another process is running it)")
            return {"status": "busy"}
        if sweep.is_complete(run_dir, overrides):  # finished while we waited for the lock
            return _skip_complete(run_dir, multirun, progress)
        return _run_job(cfg, run_dir, overrides, multirun, progress)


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


def _run_job(cfg, run_dir: Path, overrides, multirun: bool, progress) -> dict:
    from epistrap import sweep
    from epistrap.utils import EpistrapError

    for name in ("summary.json", "error.txt"):  # another configuration's or a failed try's
        stale = run_dir / name
        if stale.exists():
            stale.unlink()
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


def main(argv):
    run_hydra("evaluate", run_evaluate, argv)
