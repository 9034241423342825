"""checkpoint.pt: everything to evaluate a policy or continue training it.

Saved atomically (temp file + rename), so a crash never leaves a half-written checkpoint.
Loading validates the file and names what is wrong in one line.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from epistrap.utils import EpistrapError, atomic_torch_save

FORMAT = "epistrap.checkpoint.v1"


def save_checkpoint(path: Path, **state: Any) -> Path:
    state["format"] = FORMAT
    return atomic_torch_save(state, Path(path))


def load_checkpoint(path: str | Path) -> dict:
    path = Path(path).expanduser()
    if not path.is_file():
        raise EpistrapError(f"checkpoint {str(path)!r} does not exist")
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as e:  # corrupt, truncated or not a torch file
        raise EpistrapError(
            f"checkpoint {str(path)!r} is not a readable checkpoint ({type(e).__name__})"
        ) from None
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise EpistrapError(
            f"checkpoint {str(path)!r} is not an epistrap checkpoint (no {FORMAT!r} marker)"
        )
    for key in ("actor", "critic", "config", "frames", "obs_dim"):
        if key not in state:
            raise EpistrapError(f"checkpoint {str(path)!r} lacks {key!r}")
    return state
