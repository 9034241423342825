"""``epistrap train [overrides]``: the Hydra app around :func:`epistrap.train.train`."""

from __future__ import annotations

from epistrap.hydra_app import run_hydra


def task(cfg, run_dir):
    import warnings

    warnings.filterwarnings("ignore")
    from epistrap.train import train

    summary = train(cfg, run_dir)
    print(
        f"epistrap train: {summary['frames']} frames, {summary['fps_this_run']:.0f} frames/s -> {run_dir}"
    )


def main(argv):
    run_hydra("train", task, argv)
