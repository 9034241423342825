"""Thin command bodies for evaluate / calibrate / multirun / analyze.

``run_evaluate`` is the Hydra task of ``epistrap evaluate`` and of every ``epistrap multirun``
job; the sweep plumbing (job count, skip-if-complete, failed summaries, the end report) lives in
:mod:`epistrap.sweep`.
"""

from __future__ import annotations

import os
import sys
import textwrap
import time
from pathlib import Path


# ------------------------------------------------------------------------- evaluate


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
    overrides. Multirun: any error becomes ``summary.json`` ``status: failed`` and the job
    returns normally, so the other jobs go on. Single run: EpistrapError propagates (one line),
    an unexpected error is recorded in a failed ``summary.json`` and re-raised."""
    import warnings

    warnings.filterwarnings("ignore")
    from epistrap import sweep
    from epistrap.utils import EpistrapError

    run_dir = Path(run_dir)
    multirun = _is_multirun()
    overrides = _task_overrides()

    def progress(cid, status):
        if multirun:
            print(sweep.progress_line(_sweep_dir(run_dir), cid, status), flush=True)

    if sweep.is_complete(run_dir, overrides):
        summary = sweep.read_summary(run_dir)
        if multirun:
            progress(summary.get("configuration_id", "?"), "skip (complete)")
        else:
            print(f"epistrap evaluate: {summary.get('configuration_id', '?')}: skip (complete), "
                  f"{run_dir} already holds it", flush=True)
        return summary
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


# ------------------------------------------------------------------------- multirun

MULTIRUN_HELP = textwrap.dedent(
    """\
    usage: epistrap multirun [sweep=NAME] [OVERRIDE ...]

    Sweep `epistrap evaluate` over a grid of configurations: a Hydra multirun, one job (one job
    dir with episodes.csv, trace.csv, summary.json) per configuration (env, observation half,
    dynamics half, seed), each evaluated under C1-C4 with paired episode seeds.

    sweeps (conf/sweep/):
      paper (default)  the paper's 120 configurations on Walker2d-v5 with the shipped agent:
                       +stressor=combined, +observation in {mask1,mask2,mask3,mask4,mask6}
                       x +dynamics in {delay1,delay2,delay3,mass1_5,mass2_0,gear0_6}
                       x seed in {0,1,2,3}
      tiny             2 observation x 2 dynamics halves x 1 seed (smoke test / demo)
    Any grid can be given on the command line; a swept key replaces that axis of the sweep:
      epistrap multirun +observation=mask1,mask2 +dynamics=delay1,gear0_6 seed=0,1
      epistrap multirun episodes=5 checkpoint=outputs/train/walker2d/DATE/checkpoint.pt
    Halves: conf/observation/ (mask1..mask6, noise0_1), conf/dynamics/ (delay1..3, mass1_5,
    mass2_0, gear0_6, friction0_5); they patch the +stressor's halves.

    launchers:
      (default)                       joblib: local parallel jobs, hydra.launcher.n_jobs=-1
                                      (one per core); e.g. hydra.launcher.n_jobs=2
      hydra/launcher=submitit_local   submitit processes on this machine
      hydra/launcher=submitit_slurm   one SLURM job per configuration, e.g.
          hydra.launcher.partition=cpu hydra.launcher.timeout_min=60
          hydra.launcher.cpus_per_task=1 hydra.launcher.mem_gb=4 hydra.launcher.array_parallelism=64

    output: hydra.sweep.dir (default multirun/evaluate/<sweep>/<date>_<time>, resolved once and
    printed); a progress line "[k/N done] <configuration_id> <status>" after each job; at the
    end the counts complete / failed / skipped, each failed job's error, and the next command,
    `epistrap analyze <sweep dir>`. A failing job is recorded as status "failed" in its
    summary.json and never stops the others; the exit status is 1 if any job failed.

    resume: rerun the same command with hydra.sweep.dir=DIR: jobs whose summary.json is ok and
    whose overrides match are skipped ("skip (complete)"); failed or missing ones run again.

    Other Hydra flags: `epistrap evaluate --help` lists the config groups and fields.
    """
)


def multirun(argv):
    from epistrap import sweep
    from epistrap.cli import _hydra

    argv = list(argv)
    if any(a in ("-h", "--help") for a in argv):
        print(MULTIRUN_HELP)
        return
    plan = sweep.plan(argv)
    axes = " x ".join(f"{k.lstrip('+')} {n}" for k, n in plan.axes.items()) or "a single job"
    total = "?" if plan.total is None else str(plan.total)
    print(f"epistrap multirun: sweep {plan.sweep}: {total} job(s) ({axes}), "
          f"launcher {plan.launcher or '?'} -> {plan.sweep_dir}\n"
          f"  (interrupted? rerun with hydra.sweep.dir={plan.sweep_dir}: complete jobs are skipped)",
          flush=True)
    start = time.time()
    os.environ[sweep.TOTAL_ENV] = total
    os.environ[sweep.START_ENV] = repr(start)
    hydra_exit = None
    # joblib/basic jobs print their own progress line; submitit jobs print to their log files
    watch = plan.launcher.startswith("submitit")
    try:
        if watch:
            with sweep.ProgressWatcher(Path(plan.sweep_dir), plan.total, start):
                _hydra("evaluate", run_evaluate, plan.args)
        else:
            _hydra("evaluate", run_evaluate, plan.args)
    except SystemExit as e:  # Hydra reports its own errors and exits; still report what is on disk
        hydra_exit = e.code
    sweep_dir = Path(plan.sweep_dir)
    statuses = sweep.job_statuses(sweep_dir, since=start) if sweep_dir.is_dir() else []
    stale = sweep.stale_job_dirs(sweep_dir, start) if sweep_dir.is_dir() else 0
    text, bad = sweep.report(plan.sweep_dir, statuses, plan.total, stale=stale)
    print(text, flush=True)
    if hydra_exit not in (None, 0):
        print(f"epistrap: error: the multirun stopped early (Hydra exit status {hydra_exit})",
              file=sys.stderr)
        raise SystemExit(hydra_exit if isinstance(hydra_exit, int) else 1)
    if bad:
        print(f"epistrap: error: {bad} of {total} job(s) failed or are missing; "
              f"rerun with hydra.sweep.dir={plan.sweep_dir} to retry them", file=sys.stderr)
        raise SystemExit(1)


# -------------------------------------------------------------------------- analyze


def analyze(argv):
    import argparse

    from epistrap.utils import EpistrapError

    parser = argparse.ArgumentParser(
        prog="epistrap analyze",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=textwrap.dedent(
            """\
            Super-additivity (paper Sec. 1.2) and kappa (Figure 2) of an `epistrap multirun` sweep.
            Reads every job dir (a folder with .hydra/) under SWEEP_DIR; failed or missing jobs
            are listed in failed_jobs.csv and summary.md, never dropped; a partial sweep works.

            writes to OUT (default SWEEP_DIR/analysis): interaction_effects.csv (one row per
            configuration: R_C1..R_C4, losses, additive prediction, synergy, bootstrap CI,
            p-value, class), kappa_by_condition.csv, kappa_by_configuration.csv,
            failed_jobs.csv, summary.md, tables.tex, figure2_replica.png,
            synergy_heatmap.png, kappa_by_condition.png, loss_bars.png"""
        ),
        epilog="example: epistrap analyze multirun/evaluate/paper/2026-01-01_12-00-00",
    )
    parser.add_argument("sweep_dir", metavar="SWEEP_DIR", help="the sweep dir `epistrap multirun` printed")
    parser.add_argument("--out", metavar="DIR", default=None, help="output dir (default SWEEP_DIR/analysis)")
    parser.add_argument("--n-boot", metavar="N", type=int, default=2000,
                        help="bootstrap resamples for the CIs (default 2000)")
    parser.add_argument("--seed", metavar="S", type=int, default=0, help="bootstrap / permutation seed (default 0)")
    args = parser.parse_args(argv)

    from epistrap.analysis import run_analyze

    out = run_analyze(args.sweep_dir, args.out, n_boot=args.n_boot, seed=args.seed)
    print(f"epistrap analyze: {args.sweep_dir} -> {out}")
    failed = _failed_jobs(out)
    if failed:
        print(f"  {len(failed)} failed / missing job(s) (listed in failed_jobs.csv and summary.md):")
        for row in failed[:20]:
            print(f"    {row.get('job')}: {row.get('configuration_id') or '?'}: "
                  f"{row.get('status')}: {row.get('reason')}")
        if len(failed) > 20:
            print(f"    ... and {len(failed) - 20} more")
    print(f"  summary: {out / 'summary.md'}")
    # a crashed job is an expected sweep outcome (listed, exit 0); a corrupt results file is bad
    # input: the rest is analysed and written, and the command still fails in one line
    malformed = [r for r in failed if "episodes.csv" in (r.get("reason") or "")]
    if malformed:
        first = malformed[0]
        raise EpistrapError(f"{len(malformed)} job dir(s) with an unusable episodes.csv, first "
                            f"{first.get('job')}: {first.get('reason')} (the other jobs were analysed)")


def _failed_jobs(out: Path) -> list:
    import csv

    try:
        with open(out / "failed_jobs.csv", newline="") as f:
            return list(csv.DictReader(f))
    except OSError:
        return []
