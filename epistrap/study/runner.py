"""Run a study's stage graph (:func:`epistrap.study.spec.expand`): train → select → sweep →
analyse, each job an ``epistrap`` command in its own process group, skipped when its record
says done with the same key, redone when its key changed (its old dir moved aside, never
deleted) or when it failed or was interrupted (a training run resumes from its checkpoint).

Engines: ``launcher: local`` runs the jobs one after another (each command uses the cores its
own way: training's collector, multirun's batched workers); ``submitit_local`` /
``submitit_slurm`` submit every training seed as a submitit job at once and give each sweep
``hydra/launcher=submitit_*`` so every sweep shard is a job of that engine; the study waits and
records each job's true status from its own files (:mod:`epistrap.study.state`).

Stopping: SIGTERM or SIGINT is forwarded to the running job's process group (a training run
checkpoints, a multirun stops its workers), the study waits for it (then kills what is left of
the group), records it ``interrupted`` and prints the command that resumes; complete jobs stay
complete. A job another study holds (its lock) is skipped, so two studies into one directory
never do the same work twice.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from epistrap.study.spec import Job
from epistrap.study.state import read_state, status, write_state
from epistrap.study.sweeps import first_failure
from epistrap.sweep.lock import JobLock

LOG_FILE = "study_job.log"
#: seconds a stopped job gets to write its checkpoint before its group is killed
GRACE_S = 120


def fmt_s(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


class StudyRunner:
    def __init__(self, study, jobs: list[Job], resume_cmd: str, out=print):
        self.study, self.jobs, self.resume_cmd, self.out = study, jobs, resume_cmd, out
        self.signum: int | None = None
        self.procs: list[subprocess.Popen] = []
        self.submitted: list = []
        self.attempted: set[str] = set()
        self.ran: list[float] = []

    # ----------------------------------------------------------------- signals
    def _on_signal(self, signum, _frame) -> None:
        self.signum = signum
        for p in self.procs:
            _signal_group(p, signal.SIGTERM)
        for job in self.submitted:
            job.cancel(check=False)

    def run(self) -> int:
        old = {s: signal.signal(s, self._on_signal) for s in (signal.SIGTERM, signal.SIGINT)}
        t0 = time.perf_counter()
        try:
            if self.study.launcher != "local":
                self._submit_trains()
            for job in self.jobs:
                if self.signum:
                    break
                self._maybe_run(job, t0)
        finally:
            for s, h in old.items():
                signal.signal(s, h)
        return self._finish(time.perf_counter() - t0)

    # ----------------------------------------------------------------- one job
    def _ready(self, job: Job) -> tuple[bool, str]:
        st, why = status(job)
        if st == "done":
            return False, "done"
        if st == "running":
            return False, "running elsewhere"
        blocked = [d.id for d in job.deps if status(d)[0] != "done"]
        if blocked:
            return False, f"waits for {blocked[0]}"
        return True, st

    def _maybe_run(self, job: Job, t0: float) -> None:
        if job.id in self.attempted:  # the engine ran it in this invocation already
            return
        ready, st = self._ready(job)
        if not ready:
            return
        with JobLock(job.dir) as held:
            if not held:
                return
            if st == "stale":
                _move_aside(job)
            if missing := self._missing_checkpoint(job):  # fail at once, not in each of its shards
                self._record(job, False, missing, 0.0, time.perf_counter() - t0)
                return
            start = time.perf_counter()
            ok, reason = self._execute(job)
            self._record(job, ok, reason, time.perf_counter() - start, time.perf_counter() - t0)

    def _missing_checkpoint(self, job: Job) -> str:
        """Why a sweep of a ``checkpoints`` entry cannot start: its file is not there."""
        path = job.extra.get("checkpoint")
        if job.stage != "sweep" or path not in self.study.checkpoints.values():
            return ""
        return "" if Path(path).is_file() else f"checkpoint {path} does not exist"

    def _record(self, job: Job, ok: bool, reason: str, seconds: float, elapsed: float,
                **extra) -> None:  # fmt: skip
        """A job's end: done, else interrupted (a stop signal) or failed; its record and line."""
        state = "done" if ok else ("interrupted" if self.signum else "failed")
        reason = "" if ok else reason.split("; resume:")[0] or "stopped"  # the study prints its own
        write_state(job, state, seconds, reason, **extra)
        self.ran.append(seconds)
        self._progress(job, state, seconds, reason, elapsed)

    def _execute(self, job: Job) -> tuple[bool, str]:
        from epistrap.study.commands import job_argv

        argv = job_argv(job, self.study)
        if job.stage == "analyse":
            _set_aside_unused(job)
        job.dir.mkdir(parents=True, exist_ok=True)
        with open(job.dir / LOG_FILE, "a") as log:
            log.write(f"$ epistrap {' '.join(argv)}\n")
            log.flush()
            proc = subprocess.Popen(_python_argv(argv), stdout=log, stderr=subprocess.STDOUT,
                                    start_new_session=True)  # fmt: skip
            self.procs.append(proc)
            try:
                rc = self._wait(proc)
            finally:
                self.procs.remove(proc)
                _signal_group(proc, signal.SIGKILL)  # workers the command left behind
        return self._outcome(job, rc)

    def _wait(self, proc: subprocess.Popen) -> int:
        stopped_at = None
        while True:
            try:
                return proc.wait(timeout=0.5)
            except subprocess.TimeoutExpired:
                pass
            if self.signum and stopped_at is None:
                stopped_at = time.monotonic()
            if stopped_at is not None and time.monotonic() - stopped_at > GRACE_S:
                _signal_group(proc, signal.SIGKILL)

    def _outcome(self, job: Job, rc: int) -> tuple[bool, str]:
        from epistrap.study.state import outputs_ok

        ok, why = outputs_ok(job)
        if rc == 0 and ok:
            return True, ""
        reason = _error_line(job.dir / LOG_FILE) or (why if rc == 0 else f"exit status {rc}")
        if job.stage == "sweep" and first_failure(job.dir):
            reason = f"{why}; first: {first_failure(job.dir)}"
        return False, reason

    # ----------------------------------------------------------------- submitit
    def _submit_trains(self) -> None:
        """Every runnable training seed as one submitit job, all at once, and wait for them;
        then the stages that continue them (``after``), wave by wave."""
        while not self.signum and self._submit_wave():
            pass

    def _submit_wave(self) -> bool:
        """One wave of :meth:`_submit_trains`; False when none was runnable."""
        from epistrap.study.commands import job_argv, submitit_executor

        pending = [j for j in self.jobs if j.stage == "train" and j.id not in self.attempted
                   and self._ready(j)[0]]  # fmt: skip
        if not pending:
            return False
        locks = [(j, JobLock(j.dir)) for j in pending]
        held = [(j, lk) for j, lk in locks if lk.__enter__()]
        try:
            runs = []
            for job, _ in held:
                if read_state(job) and status(job)[0] == "stale":
                    _move_aside(job)
                job.dir.mkdir(parents=True, exist_ok=True)
                ex = submitit_executor(self.study, job.dir / "submitit")
                import submitit

                cmd = _python_argv(job_argv(job, self.study))
                sub = ex.submit(submitit.helpers.CommandFunction(cmd, cwd=os.getcwd()))
                self.submitted.append(sub)
                self.attempted.add(job.id)
                runs.append((job, sub, time.perf_counter()))
            self._wait_submitted(runs)
        finally:
            for _, lk in held:
                lk.__exit__(None, None, None)
        return bool(runs)

    def _wait_submitted(self, runs) -> None:
        t0 = time.perf_counter()
        for job, sub, start in runs:
            while not sub.done() and not self.signum:
                time.sleep(0.5)
            if self.signum:
                sub.cancel(check=False)
            ok, why = self._outcome(job, 0)  # the job's own files, not the engine's word
            if not ok and sub.done() and not self.signum:
                why = _submitit_error(sub) or why
            self._record(job, ok, why, time.perf_counter() - start, time.perf_counter() - t0,
                         engine_job=str(sub.job_id))  # fmt: skip

    # ----------------------------------------------------------------- output
    def _progress(self, job: Job, state: str, seconds: float, reason: str, elapsed: float):
        recorded = [_recorded(j) for j in self.jobs]  # this process holds some locks: no status()
        done, failed = recorded.count("done"), recorded.count("failed")
        left = len(self.jobs) - done - failed
        eta = fmt_s(left * sum(self.ran) / len(self.ran)) if self.ran and left else "0m00s"
        why = f": {reason}" if reason and state != "done" else ""
        self.out(f"[study {self.study.name}] {done}/{len(self.jobs)} done, {failed} failed · "
                 f"{job.id} {state} in {fmt_s(seconds)}{why} · elapsed {fmt_s(elapsed)}, "
                 f"ETA ~{eta}", flush=True)  # fmt: skip

    def _finish(self, wall: float) -> int:
        states = [status(j)[0] for j in self.jobs]
        done, failed = states.count("done"), states.count("failed")
        elsewhere = states.count("running")
        rest = len(states) - done - failed
        self.out(f"[study {self.study.name}] {done}/{len(states)} done, {failed} failed, "
                 f"{rest} not done; this run {fmt_s(wall)}", flush=True)  # fmt: skip
        if elsewhere:
            self.out(f"  {elsewhere} job(s) running in another process: rerun when it ends")
        if self.signum:
            name = signal.Signals(self.signum).name
            self.out(f"epistrap study: stopped by {name}; complete jobs kept, the running one "
                     f"marked interrupted; resume: {self.resume_cmd}", flush=True)  # fmt: skip
            return 128 + self.signum
        return 0 if done == len(states) else 1


def _recorded(job: Job) -> str:
    """The job's recorded status for its current key ('' when none)."""
    rec = read_state(job)
    return rec.get("status", "") if rec.get("key") == job.key else ""


def _python_argv(argv: list[str]) -> list[str]:
    if argv and argv[0] == "__select__":
        return [sys.executable, "-m", "epistrap.study.select", *argv[1:]]
    return [sys.executable, "-m", "epistrap.cli", *argv]


def _signal_group(proc: subprocess.Popen, sig: int) -> None:
    try:
        os.killpg(proc.pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


def _move_aside(job: Job) -> None:
    """A job whose inputs changed: its old dir becomes ``DIR.old-<key>`` (results never lost)."""
    if job.dir.exists():
        old_key = read_state(job).get("key", "unknown")
        dest = job.dir.with_name(f"{job.dir.name}.old-{old_key}")
        if dest.exists():
            shutil.rmtree(dest)
        job.dir.rename(dest)


def _set_aside_unused(analysis: Job) -> None:
    """Sweep dirs under the analysed dir that are no agent of the study now (a seed or agent
    removed from the study file) move to ``<study>/unused/``: analysed they would be counted."""
    if not analysis.deps:
        return
    sweep_dir = analysis.deps[0].dir.parent
    keep = {d.dir.name for d in analysis.deps}
    for d in sorted(sweep_dir.iterdir()) if sweep_dir.is_dir() else []:
        if d.is_dir() and d.name not in keep:
            dest = sweep_dir.parent.parent / "unused" / sweep_dir.name / d.name
            dest.parent.mkdir(parents=True, exist_ok=True)
            if dest.exists():
                shutil.rmtree(dest)
            d.rename(dest)


def _error_line(log: Path) -> str:
    """The command's one-line error (``epistrap: error: ...``), the last one in its log."""
    try:
        lines = log.read_text(errors="replace").splitlines()
    except OSError:
        return ""
    errs = [ln.split("error:", 1)[1].strip() for ln in lines if ln.startswith("epistrap: error:")]
    return errs[-1] if errs else ""


def _submitit_error(sub) -> str:
    """The command's one-line error from the engine's report of a failed job: its
    ``epistrap: error:`` line, else how the process ended (a signal, an exit status)."""
    try:
        sub.result()
    except Exception as e:  # noqa: BLE001 - the engine's failure, reported in one line
        lines = [ln.strip() for ln in str(e).splitlines() if ln.strip()]
        ours = [ln for ln in lines if "epistrap: error:" in ln]
        if ours:
            return ours[-1].split("error:", 1)[1].strip()
        for ln in lines:
            m = re.search(r"died with <Signals\.(\w+)|returned non-zero exit status (\d+)", ln)
            if m:
                return f"the command died with {m[1]}" if m[1] else f"exit status {m[2]}"
        return (lines or [type(e).__name__])[-1][:300]
    return ""
