"""``epistrap calibrate [overrides]``: the Hydra app around :func:`epistrap.calibrate.calibrate`."""

from __future__ import annotations

from pathlib import Path

from epistrap.hydra_app import run_hydra


def task(cfg, run_dir) -> None:
    import warnings

    warnings.filterwarnings("ignore")
    from epistrap.calibrate import calibrate, print_calibration

    print_calibration(calibrate(cfg, Path(run_dir)), Path(run_dir))


def main(argv):
    run_hydra("calibrate", task, argv)
