"""``summary.json`` of a training run: what ran (env, agent, trainer, stressor or randomisation,
seed), how far (frames, wall-clock, frames/s this run), the last return, the checkpoint and the
package versions."""

from __future__ import annotations

from typing import Any

import numpy as np

from epistrap.envs import half_names
from epistrap.utils.versions import package_versions


def _condition(cfg: Any) -> str:
    if cfg.stressor is not None:
        return cfg.stressor.condition
    return "randomized" if cfg.get("randomize") is not None else "C1"


def run_summary(trainer: Any, wall: float, start_frames: int) -> dict:
    """The summary of ``trainer``'s run after ``wall`` seconds that started at ``start_frames``."""
    cfg, last = trainer.cfg, [r for r in trainer.log_rows[-10:] if r["episodes"] > 0]
    obs_name, dyn_name = half_names(cfg.stressor, cfg.env)
    return {
        "status": "ok",
        "env": cfg.env.name,
        "gym_id": cfg.env.gym_id,
        "agent": trainer.a.name,
        "trainer": trainer.a.get("trainer") or "ppo",
        "stressor": cfg.stressor.name if cfg.stressor is not None else None,
        "randomize": cfg.randomize.name if cfg.get("randomize") is not None else None,
        "condition": _condition(cfg),
        "observation_stressor": obs_name,
        "dynamics_stressor": dyn_name,
        "seed": trainer.seed,
        "frames": trainer.frames,
        "wall_s_this_run": wall,
        "fps_this_run": (trainer.frames - start_frames) / max(wall, 1e-9),
        "final_return_mean_last10": float(np.mean([r["episode_return_mean"] for r in last]))
        if last
        else None,
        "checkpoint": str(trainer.run_dir / "checkpoint.pt"),
        "resumed_from": str(cfg.resume) if cfg.resume else None,
        "versions": package_versions(),
    }
