"""Every progress display of every command: tqdm's bar on a terminal; elsewhere (a log file, a
SLURM job, a pipe) plain lines at a modest rate — ``desc: 12,288/1,000,000 f (1 %), 5,432 f/s,
fps=5952, ret=214, ETA 3m02s`` every ``EPISTRAP_PROGRESS_S`` seconds (default 30) and once at
the end — instead of carriage-return redraws that fill a log with one endless line (#37)."""

from __future__ import annotations

import os
import sys
import time


def progress_bar(iterable=None, **kw):
    """``tqdm(iterable, **kw)`` when stderr (or ``kw['file']``) is a terminal, else
    :class:`LineProgress` with the same calls (update, set_postfix, close, iteration, ``with``)."""
    stream = kw.get("file") or sys.stderr
    if kw.get("disable") or _isatty(stream):
        from tqdm.auto import tqdm

        return tqdm(iterable, **kw)
    return LineProgress(iterable, stream=stream, **kw)


def _isatty(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def _eta(seconds: float) -> str:
    s = int(seconds)
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


class LineProgress:
    def __init__(self, iterable=None, total=None, initial=0, desc="", unit="it", stream=None,
                 interval: float | None = None, **_ignored):  # fmt: skip
        self.iterable, self.stream = iterable, stream or sys.stderr
        if total is None and iterable is not None and hasattr(iterable, "__len__"):
            total = len(iterable)
        self.total, self.n, self.start_n = total, int(initial), int(initial)
        self.desc, self.unit, self.postfix = desc, unit, ""
        self.interval = float(os.environ.get("EPISTRAP_PROGRESS_S", 30) if interval is None
                              else interval)  # fmt: skip
        self.t0 = self.last = time.monotonic()
        self.closed = False

    def __iter__(self):
        for item in self.iterable:
            yield item
            self.update(1)
        self.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def update(self, n: int = 1) -> None:
        self.n += int(n)
        if time.monotonic() - self.last >= self.interval:
            self._line()

    def set_postfix(self, refresh: bool = False, **kw) -> None:
        self.postfix = ", ".join(f"{k}={v}" for k, v in kw.items())

    def set_description(self, desc: str, refresh: bool = False) -> None:
        self.desc = desc

    def refresh(self) -> None:
        pass

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            if self.n > self.start_n:
                self._line()

    def _line(self) -> None:
        self.last = now = time.monotonic()
        rate = (self.n - self.start_n) / max(now - self.t0, 1e-9)
        parts = [f"{self.desc + ': ' if self.desc else ''}{self.n:,}"
                 + (f"/{self.total:,}" if self.total else "") + f" {self.unit}"]  # fmt: skip
        if self.total:
            parts[0] += f" ({100 * self.n / self.total:.0f} %)"
        parts.append(f"{rate:,.0f} {self.unit}/s")
        if self.postfix:
            parts.append(self.postfix)
        if self.total and rate > 0 and self.n < self.total:
            parts.append(f"ETA {_eta((self.total - self.n) / rate)}")
        print(", ".join(parts), file=self.stream, flush=True)
