"""``epistrap train [overrides]``: the Hydra app around :func:`epistrap.train.train`."""

from __future__ import annotations

import shlex

from epistrap.hydra_app import run_hydra
from epistrap.utils import EpistrapError


def resume_command(overrides: list[str], checkpoint) -> str:
    """The command line that continues an interrupted run: its overrides, ``resume=`` replaced
    by the checkpoint it left."""
    kept = [o for o in overrides if not o.lstrip("+~").startswith("resume=")]
    return shlex.join(["epistrap", "train", *kept, f"resume={checkpoint}"])


def task(cfg, run_dir):
    import warnings

    from hydra.core.hydra_config import HydraConfig

    from epistrap.rl.signals import TrainingInterrupted

    warnings.filterwarnings("ignore")
    from epistrap.train import train

    try:
        summary = train(cfg, run_dir)
    except TrainingInterrupted as e:
        overrides = list(HydraConfig.get().overrides.task)
        if not any(o.startswith("hydra.run.dir=") for o in overrides):
            overrides.append(f"hydra.run.dir={run_dir}")
        err = EpistrapError(f"{e}; resume: {resume_command(overrides, e.checkpoint)}")
        err.exit_code = e.exit_code
        raise err from None
    print(
        f"epistrap train: {summary['frames']} frames, {summary['fps_this_run']:.0f} frames/s "
        f"-> {run_dir}"
    )


def main(argv):
    run_hydra("train", task, argv)
