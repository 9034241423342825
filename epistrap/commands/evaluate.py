"""``epistrap evaluate [overrides]``: one configuration under C1-C4 (the task:
:func:`epistrap.sweep.task.run_evaluate`, which every ``epistrap multirun`` job runs too)."""

from __future__ import annotations

from epistrap.hydra_app import run_hydra
from epistrap.sweep.task import run_evaluate


def main(argv):
    run_hydra("evaluate", run_evaluate, argv)
