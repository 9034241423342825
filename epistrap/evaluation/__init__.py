"""The evaluator's engine: a driver (:mod:`.driver`) that steps the paired C1-C4 envs
(:mod:`.envbatch`) and calls its components (:mod:`.components`: κ, regime, DIS), and metric
objects (:mod:`.metrics`) that each own their episodes.csv columns; :mod:`.trace` writes
trace.csv. ``epistrap.evaluate`` wires it to the CLI and the output files."""

from epistrap.evaluation.driver import Evaluation, run_conditions
from epistrap.evaluation.envbatch import episode_seed
from epistrap.evaluation.metrics import METRICS, Metric
from epistrap.evaluation.step import KappaOut, StepData

__all__ = ["METRICS", "Evaluation", "KappaOut", "Metric", "StepData", "episode_seed",
           "run_conditions"]  # fmt: skip
