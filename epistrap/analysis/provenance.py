"""``provenance.json`` of an analysis dir: what made it (the report's last section, #38)."""

from __future__ import annotations

import hashlib
import os
import platform
import shlex
import sys
from datetime import datetime, timezone
from pathlib import Path

from epistrap.utils.versions import package_versions


def config_hash(sweep_dir: Path, exclude: Path | None = None) -> str:
    """First 12 hex digits of a SHA-256 over every job's resolved ``.hydra/config.yaml``
    (sorted by job path): two analyses of the same jobs share it, any changed job changes it."""
    h = hashlib.sha256()
    for cfg in sorted(Path(sweep_dir).rglob(".hydra/config.yaml")):
        if exclude is not None and Path(exclude) in cfg.parents:
            continue
        h.update(str(cfg.parent.parent.relative_to(sweep_dir)).encode())
        h.update(cfg.read_bytes())
    return h.hexdigest()[:12]


def cpu_model() -> str:
    """The CPU's model name (/proc/cpuinfo on Linux), else the platform's machine type."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def provenance(sweep_dir: Path, n_jobs: int, n_failed: int, exclude: Path | None = None) -> dict:
    """The command line, sweep dir, config hash, job counts, versions, machine and date."""
    from importlib import metadata

    try:  # the installed distribution's (tests/test_version.py: = epistrap.__version__)
        ours = metadata.version("epistrap")
    except metadata.PackageNotFoundError:
        ours = "not installed"
    versions = {"epistrap": ours, **{k: v for k, v in package_versions().items() if v}}
    return {
        "command": shlex.join([Path(sys.argv[0]).name, *sys.argv[1:]]),
        "sweep_dir": str(Path(sweep_dir).resolve()),
        "config_hash": config_hash(sweep_dir, exclude),
        "jobs": f"{n_jobs} job dirs, {n_failed} failed or missing",
        "versions": versions,
        "machine": f"{cpu_model()}, {os.cpu_count()} CPUs, {platform.system()} "
        f"{platform.release()}",
        "python": platform.python_version(),
        "date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
    }
