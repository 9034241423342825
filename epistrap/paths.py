"""Where the Hydra conf tree and shipped assets live (relative to the package, not the cwd)."""

from __future__ import annotations

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent


def conf_dir() -> Path:
    """The conf/ tree: beside the package in a source checkout (editable install), or packaged
    as ``epistrap/conf`` in a wheel."""
    for cand in (PACKAGE_DIR.parent / "conf", PACKAGE_DIR / "conf"):
        if (cand / "train.yaml").is_file():
            return cand
    raise FileNotFoundError(f"epistrap conf/ tree not found next to {PACKAGE_DIR}")


def assets_dir() -> Path:
    return PACKAGE_DIR / "assets"


REFERENCE_AGENT = "walker2d_lstm_ppo"


def reference_checkpoint() -> Path:
    return assets_dir() / REFERENCE_AGENT / "checkpoint.pt"
