"""Atomic writes: write to a temp file in the same folder, then rename, so no reader ever sees a
half-written file and a crash mid-write leaves the previous version intact."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any


def _atomic(path: Path, write: Callable[[str], None]) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        write(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file normal permissions
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def atomic_write_text(path: Path, text: str) -> Path:
    def write(tmp: str) -> None:
        with open(tmp, "w") as f:
            f.write(text)

    return _atomic(path, write)


def atomic_write_bytes(path: Path, data: bytes) -> Path:
    def write(tmp: str) -> None:
        with open(tmp, "wb") as f:
            f.write(data)

    return _atomic(path, write)


def atomic_torch_save(obj: Any, path: Path) -> Path:
    import torch

    return _atomic(path, lambda tmp: torch.save(obj, tmp))


def atomic_write_csv(df, path: Path, **kwargs) -> Path:
    """Write a pandas DataFrame atomically (index=False unless given)."""
    kwargs.setdefault("index", False)
    return _atomic(path, lambda tmp: df.to_csv(tmp, **kwargs))


def read_run_csv(run_dir: Path, name: str = "train_log.csv"):
    """A run dir's CSV as a DataFrame: ``name`` or, where a kept result was gzipped to save
    space, ``name + ".gz"``. A FileNotFoundError names both."""
    import pandas as pd

    run_dir = Path(run_dir)
    for path in (run_dir / name, run_dir / f"{name}.gz"):
        if path.is_file():
            return pd.read_csv(path)
    raise FileNotFoundError(f"{run_dir}: no {name} or {name}.gz")
