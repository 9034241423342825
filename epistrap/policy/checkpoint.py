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


#: actor state keys of the running observation normaliser (data statistics, not weights)
_NORMALISER_SUFFIXES = (".mean", ".var", ".count")


def average_checkpoints(paths: list[str | Path]) -> dict:
    """One checkpoint whose actor and critic weights are the mean of ``paths``' (uniform
    checkpoint averaging, a remedy for PPO's checkpoint-to-checkpoint swing); everything else —
    the observation normaliser's statistics, optimiser, RNG, logs, frames — is the last
    checkpoint's (by frames), and ``averaged_from`` lists the averaged frame counts. The
    checkpoints must share one architecture (a one-line error names the first that does not)."""
    if not paths:
        raise EpistrapError("average_checkpoints: no checkpoints given")
    loaded = sorted(((load_checkpoint(p), p) for p in paths), key=lambda sp: int(sp[0]["frames"]))
    states = [st for st, _ in loaded]
    out = dict(states[-1])
    for part in ("actor", "critic"):
        ref = states[-1][part]
        for st, p in loaded:
            if st[part].keys() != ref.keys() or any(st[part][k].shape != ref[k].shape for k in ref):
                raise EpistrapError(f"checkpoint {str(p)!r}: {part} weights differ in shape")
        out[part] = {
            k: v if k.endswith(_NORMALISER_SUFFIXES) or not v.is_floating_point()
            else torch.stack([st[part][k] for st in states]).mean(0)
            for k, v in ref.items()
        }  # fmt: skip
    out["averaged_from"] = [int(st["frames"]) for st in states]
    return out
