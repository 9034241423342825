"""``epistrap multirun [sweep=NAME] [overrides]``: a Hydra multirun of the evaluate task."""

from __future__ import annotations

import os
import signal
import sys
import textwrap
import time
from pathlib import Path

from epistrap.hydra_app import run_hydra
from epistrap.sweep.task import run_evaluate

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
      epistrap multirun checkpoint=nominal,robust_single,robust_joint
                       (the grid for each shipped agent, compared side by side)
    Halves: conf/observation/ (mask1..mask6, noise0_1), conf/dynamics/ (delay1..3, mass1_5,
    mass2_0, gear0_6, friction0_5); they patch the +stressor's halves.

    launchers:
      (default)                       batched: one long-lived worker per core
                                      (hydra.launcher.n_jobs=-1; e.g. hydra.launcher.n_jobs=2),
                                      each evaluating chunks of hydra.launcher.batch_jobs=30 jobs
                                      in lockstep (one policy call per step for the chunk; each
                                      job still writes its own dir); episodes several jobs of a
                                      chunk simulate alike (C1 of one seed, ...) are simulated once
                                      (hydra.launcher.share_rows=false: each job simulates all);
                                      hydra.launcher.fuse=false rolls them out one by one (bit for
                                      bit `epistrap evaluate`)
      hydra/launcher=joblib           one Hydra job per configuration, hydra.launcher.n_jobs=-1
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

    analysis: when the jobs end, the sweep analyses itself into SWEEP_DIR/analysis/ (the same
    code as `epistrap analyze`: interaction_effects.csv, summary.md, tables.tex, the plots); a
    partial or failed sweep analyses what finished and lists what is missing. --no-analyze
    skips it; `epistrap analyze DIR` re-runs or combines analyses.

    two multiruns into one sweep dir share the work: a job another process is running is
    skipped ("skip (another process is running it)") and counted missing by this one.

    Other Hydra flags: `epistrap evaluate --help` lists the config groups and fields.
    """
)


def analyse_sweep(sweep_dir: Path, missing: int) -> None:
    """The sweep's own analysis (``epistrap analyze``'s code) into SWEEP_DIR/analysis; a sweep
    with nothing usable says so in one line and keeps its exit status."""
    from epistrap.analysis import run_analyze
    from epistrap.utils import EpistrapError

    note = f" ({missing} job(s) failed or missing: analysed what finished)" if missing else ""
    print(f"epistrap multirun: analysing {sweep_dir}{note} ...", flush=True)
    try:
        out = run_analyze(sweep_dir)
    except EpistrapError as e:
        print(f"epistrap multirun: no analysis: {e}", file=sys.stderr, flush=True)
        return
    print(f"  -> {out}/summary.md, interaction_effects.csv, tables.tex, *.png", flush=True)
    print(f"  report: {out / 'report.html'}", flush=True)


class _ValidateFirstJobOnly:
    """Hydra's sweeper composes every job of a batch in the parent before launching any (0.36 s
    a job: 43 s of a 120-job sweep on one core while the workers wait). ``sweep.plan`` has
    checked every group choice and key already; the first job stays validated so a config
    that cannot compose still fails before the launch, and every job composes again in its
    worker, where a failure is that job's alone."""

    def __enter__(self):
        from hydra.plugins.sweeper import Sweeper

        self._orig = Sweeper.validate_batch_is_legal
        orig = self._orig
        Sweeper.validate_batch_is_legal = lambda self, batch: orig(self, list(batch)[:1])
        return self

    def __exit__(self, *exc):
        from hydra.plugins.sweeper import Sweeper

        Sweeper.validate_batch_is_legal = self._orig
        return False


def main(argv):
    from epistrap import sweep

    argv = list(argv)
    if any(a in ("-h", "--help") for a in argv):
        print(MULTIRUN_HELP)
        return
    analyze = "--no-analyze" not in argv
    argv = [a for a in argv if a != "--no-analyze"]
    plan = sweep.plan(argv)
    axes = " x ".join(f"{k.lstrip('+')} {n}" for k, n in plan.axes.items()) or "a single job"
    total = "?" if plan.total is None else str(plan.total)
    print(
        f"epistrap multirun: sweep {plan.sweep}: {total} job(s) ({axes}), "
        f"launcher {plan.launcher or '?'} -> {plan.sweep_dir}\n"
        f"  (interrupted? rerun with hydra.sweep.dir={plan.sweep_dir}: complete jobs are skipped)",
        flush=True,
    )
    start = time.time()
    os.environ[sweep.TOTAL_ENV] = total
    os.environ[sweep.START_ENV] = repr(start)
    hydra_exit = None
    # joblib/basic jobs print their own progress line; submitit jobs print to their log files
    watch = plan.launcher.startswith("submitit")
    try:
        with _ValidateFirstJobOnly():
            if watch:
                with sweep.ProgressWatcher(Path(plan.sweep_dir), plan.total, start):
                    run_hydra("evaluate", run_evaluate, plan.args)
            else:
                run_hydra("evaluate", run_evaluate, plan.args)
    except SystemExit as e:  # Hydra reports its own errors and exits; still report what is on disk
        hydra_exit = e.code
    sweep_dir = Path(plan.sweep_dir)
    statuses = sweep.job_statuses(sweep_dir, since=start) if sweep_dir.is_dir() else []
    stale = sweep.stale_job_dirs(sweep_dir, start) if sweep_dir.is_dir() else 0
    text, bad = sweep.report(plan.sweep_dir, statuses, plan.total, stale=stale)
    print(text, flush=True)
    if analyze and hydra_exit in (None, 0) and sweep_dir.is_dir():
        analyse_sweep(sweep_dir, missing=bad)
    if hydra_exit in (128 + signal.SIGTERM, 128 + signal.SIGINT):  # the launcher's workers ended
        name = signal.Signals(hydra_exit - 128).name
        print(f"epistrap: error: stopped by {name}: every worker ended, complete jobs kept; "
              f"resume: rerun the same command with hydra.sweep.dir={plan.sweep_dir}",
              file=sys.stderr)  # fmt: skip
        raise SystemExit(hydra_exit)
    if hydra_exit not in (None, 0):
        print(
            f"epistrap: error: the multirun stopped early (Hydra exit status {hydra_exit})",
            file=sys.stderr,
        )
        raise SystemExit(hydra_exit if isinstance(hydra_exit, int) else 1)
    if bad:
        print(
            f"epistrap: error: {bad} of {total} job(s) failed or are missing; "
            f"rerun with hydra.sweep.dir={plan.sweep_dir} to retry them",
            file=sys.stderr,
        )
        raise SystemExit(1)
