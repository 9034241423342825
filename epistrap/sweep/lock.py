"""A per-job lock, so two ``epistrap multirun`` into one sweep dir never run the same job twice:
the first holds ``JOB/.lock`` (an exclusive ``flock``) while it evaluates, the second skips the
job. The kernel drops the lock when the process ends, however it ends (no stale locks)."""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

LOCK_NAME = ".lock"


class JobLock:
    """``with JobLock(job_dir) as held:`` — ``held`` is False when another process has it."""

    def __init__(self, job_dir: Path):
        self.path = Path(job_dir) / LOCK_NAME
        self._fd: int | None = None

    def __enter__(self) -> bool:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            return False
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd
        return True

    def __exit__(self, *exc) -> None:
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    @staticmethod
    def held_elsewhere(job_dir: Path) -> bool:
        """Whether another process holds ``job_dir``'s lock now (a probe: no dir or lock file
        is created, the lock is released at once when free)."""
        path = Path(job_dir) / LOCK_NAME
        if not path.is_file():
            return False
        fd = os.open(path, os.O_RDWR)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        else:
            fcntl.flock(fd, fcntl.LOCK_UN)
            return False
        finally:
            os.close(fd)
