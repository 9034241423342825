"""Hydra job dirs of a sweep: found and named the same way by `multirun` and `analyze`."""

from __future__ import annotations

import os
import re
from pathlib import Path


def _natural_key(path: Path):
    return [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", path.as_posix())]


def find_job_dirs(
    sweep_dir: Path, exclude: Path | None = None, include_root: bool = True
) -> list[Path]:
    """Directories holding ``.hydra/`` under ``sweep_dir``, naturally sorted (0, 1, ..., 10);
    skips hidden dirs, ``analysis/`` at the top and ``exclude`` (an output dir);
    ``include_root=False`` leaves ``sweep_dir`` itself out."""
    sweep_dir = Path(sweep_dir)
    skip = {(sweep_dir / "analysis").resolve()}
    if exclude is not None:
        skip.add(Path(exclude).resolve())
    jobs = []
    for root, dirs, _ in os.walk(sweep_dir):
        rootp = Path(root)
        if (rootp / ".hydra").is_dir() and (include_root or rootp != sweep_dir):
            jobs.append(rootp)
        dirs[:] = [d for d in dirs if not d.startswith(".") and (rootp / d).resolve() not in skip]
    return sorted(jobs, key=_natural_key)


def hydra_overrides(job: Path) -> list[str]:
    """The job's ``.hydra/overrides.yaml`` entries (plain line parsing: a broken file gives [])."""
    try:
        return [
            ln[2:].strip().strip("'\"")
            for ln in (Path(job) / ".hydra" / "overrides.yaml").read_text().splitlines()
            if ln.startswith("- ")
        ]
    except OSError:
        return []
