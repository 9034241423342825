"""Where the Hydra conf tree and shipped assets live (relative to the package, not the cwd), and
the shipped reference agents by name (``checkpoint=nominal|robust_single|robust_joint|adaptive``)."""

from __future__ import annotations

import hashlib
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent

#: shipped agent name -> folder under epistrap/assets/ (checkpoint, config, logs, calibration)
AGENTS = {
    "nominal": "walker2d_lstm_ppo",
    "robust_single": "walker2d_robust_single",
    "robust_joint": "walker2d_robust_joint",
    "adaptive": "walker2d_adaptive",
}
DEFAULT_AGENT = "nominal"
REFERENCE_AGENT = AGENTS[DEFAULT_AGENT]


def conf_dir() -> Path:
    """The conf/ tree: beside the package in a source checkout (editable install), or packaged
    as ``epistrap/conf`` in a wheel."""
    for cand in (PACKAGE_DIR.parent / "conf", PACKAGE_DIR / "conf"):
        if (cand / "train.yaml").is_file():
            return cand
    raise FileNotFoundError(f"epistrap conf/ tree not found next to {PACKAGE_DIR}")


def assets_dir() -> Path:
    return PACKAGE_DIR / "assets"


def agent_dir(name: str) -> Path:
    return assets_dir() / AGENTS[name]


def reference_checkpoint(name: str = DEFAULT_AGENT) -> Path:
    return agent_dir(name) / "checkpoint.pt"


def shipped_agents() -> list:
    return [n for n in AGENTS if reference_checkpoint(n).is_file()]


def resolve_checkpoint(value: str | None) -> tuple[Path, str]:
    """``checkpoint=`` value -> (path, agent id). None -> the default agent; a shipped name ->
    its checkpoint; anything with a path separator or a ``.pt`` suffix -> that file, identified
    by ``ckpt-<first 8 hex of its sha1>``. Another bare word is a one-line error listing the names."""
    from epistrap.utils import EpistrapError

    value = DEFAULT_AGENT if value in (None, "") else str(value)
    if value in AGENTS:
        path = reference_checkpoint(value)
        if not path.is_file():
            raise EpistrapError(
                f"checkpoint={value}: that agent is not shipped in this install "
                f"(shipped: {', '.join(shipped_agents())})"
            )
        return path, value
    path = Path(value).expanduser()
    if path.is_dir():  # a run dir: its checkpoint
        path = path / "checkpoint.pt"
    for name in shipped_agents():  # a shipped agent given by its path keeps its name
        if path.exists() and path.resolve() == reference_checkpoint(name).resolve():
            return path, name
    if "/" not in value and path.suffix != ".pt" and not path.exists():
        raise EpistrapError(
            f"checkpoint={value!r}: not a shipped agent ({', '.join(shipped_agents())}) "
            "nor a checkpoint path"
        )
    return path, checkpoint_id(path)


def file_sha1(path: Path) -> str:
    """Hex sha1 of a file's bytes (agent ids, the κ pre-training cache key)."""
    return hashlib.sha1(Path(path).read_bytes()).hexdigest()


def checkpoint_id(path: Path) -> str:
    """Short content hash of an unnamed checkpoint (``ckpt-`` + 8 hex), '?' if unreadable."""
    try:
        return f"ckpt-{file_sha1(path)[:8]}"
    except OSError:
        return "ckpt-?"
