"""Stopping a training run cleanly on SIGTERM / SIGINT (SLURM preemption, ``timeout``, Ctrl-C).

:class:`StopSignals` turns the first signal into a flag the trainer reads after each batch (it
then checkpoints at that batch and raises :class:`TrainingInterrupted`); a second signal
interrupts at once. Collector worker processes ignore both (:func:`ignore_in_worker`): the
trainer process shuts them down after its checkpoint, so a signal sent to the whole process
group (``timeout``, SLURM) does not kill the batch being collected."""

from __future__ import annotations

import multiprocessing
import signal
import threading
from pathlib import Path

from epistrap.utils import EpistrapError

SIGNALS = (signal.SIGTERM, signal.SIGINT)


class TrainingInterrupted(EpistrapError):
    """Raised after the checkpoint of an interrupted run is written; exit code 128 + signal."""

    def __init__(self, signum: int, frames: int, checkpoint: Path):
        self.signum, self.frames, self.checkpoint = signum, frames, Path(checkpoint)
        self.exit_code = 128 + int(signum)
        name = signal.Signals(signum).name
        super().__init__(f"{name} at {frames} frames: checkpoint written to {checkpoint}")


class StopSignals:
    """Context manager: ``signum`` is 0 until SIGTERM or SIGINT arrives (main thread only)."""

    def __init__(self):
        self.signum = 0
        self._previous: dict = {}

    def _handle(self, signum, frame):
        if self.signum:  # a second signal: stop now
            signal.signal(signum, signal.SIG_DFL)
            raise KeyboardInterrupt
        self.signum = signum

    def __enter__(self) -> StopSignals:
        if threading.current_thread() is threading.main_thread():
            for s in SIGNALS:
                self._previous[s] = signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for s, h in self._previous.items():
            signal.signal(s, h)


def ignore_in_worker() -> None:
    """In a collector worker process: leave SIGTERM / SIGINT to the trainer process."""
    if multiprocessing.parent_process() is not None:
        for s in SIGNALS:
            signal.signal(s, signal.SIG_IGN)


def worker_env(make, run_dir=None):
    """The async collector's env constructor (runs in its worker): signals ignored, TorchRL's
    INFO lines to ``run_dir/torchrl.log`` as in the trainer's process (the worker imports its
    own logging), then ``make()``."""
    ignore_in_worker()
    if run_dir is not None:
        from epistrap.rl.logging import library_chatter_to_file

        library_chatter_to_file(run_dir)
    return make()
