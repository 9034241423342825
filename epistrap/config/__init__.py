"""Dataclass schemas for every Hydra config group, registered in Hydra's ConfigStore.

Each YAML under ``conf/<group>/`` extends its group's schema (``defaults: [schema, _self_]``) or
another option of the group that does (``agent/gru_ppo``: ``[lstm_ppo, _self_]``), so a typo or a
wrongly typed value fails at compose time with Hydra's own message. A default is written once:
here (the field's documentation says what it is), or in the YAML that changes it
(tests/test_config.py checks that no agent, kappa, regime or top-level YAML repeats one).

Value checks that a type cannot express (a negative delay, onset < 0, tau_low > tau_high) live
in ``validate_*`` functions and raise :class:`~epistrap.utils.EpistrapError` with a one-line
message naming the bad value.
"""

from __future__ import annotations

from hydra.core.config_store import ConfigStore

from epistrap.config.agent import (
    AgentConfig,
    DistilConfig,
    ExperimentConfig,
    LoggerConfig,
    MaxInfoConfig,
    SACConfig,
)
from epistrap.config.belief import BeliefConfig, BeliefPolicyConfig, TrainBeliefConfig
from epistrap.config.env import (
    EnvConfig,
    PerturbationConfig,
    RandomizeConfig,
    RandomPerturbationConfig,
    RiskConfig,
    ScheduleConfig,
    StressorConfig,
)
from epistrap.config.kappa import KappaConfig
from epistrap.config.regime import RegimeConfig
from epistrap.config.study import RecipeConfig, StudyConfig, SweepConfig
from epistrap.config.top import CalibrateConfig, EvaluateConfig, TrainConfig

__all__ = [
    "RecipeConfig",
    "StudyConfig",
    "SweepConfig",
    "AgentConfig",
    "DistilConfig",
    "BeliefConfig",
    "BeliefPolicyConfig",
    "CalibrateConfig",
    "EnvConfig",
    "EvaluateConfig",
    "ExperimentConfig",
    "KappaConfig",
    "LoggerConfig",
    "MaxInfoConfig",
    "SACConfig",
    "PerturbationConfig",
    "RandomPerturbationConfig",
    "RandomizeConfig",
    "RegimeConfig",
    "RiskConfig",
    "ScheduleConfig",
    "StressorConfig",
    "TrainBeliefConfig",
    "TrainConfig",
    "register_configs",
]


def register_configs() -> None:
    """Register every schema; YAMLs in conf/ extend them through their defaults lists."""
    cs = ConfigStore.instance()
    cs.store(name="train_schema", node=TrainConfig)
    cs.store(name="evaluate_schema", node=EvaluateConfig)
    cs.store(name="calibrate_schema", node=CalibrateConfig)
    cs.store(group="env", name="schema", node=EnvConfig)
    cs.store(group="stressor", name="schema", node=StressorConfig)
    cs.store(group="randomize", name="schema", node=RandomizeConfig)
    cs.store(group="kappa", name="schema", node=KappaConfig)
    cs.store(group="regime", name="schema", node=RegimeConfig)
    cs.store(group="agent", name="schema", node=AgentConfig)
    cs.store(group="experiment", name="schema", node=ExperimentConfig)
    cs.store(name="train_belief_schema", node=TrainBeliefConfig)
    cs.store(group="belief", name="schema", node=BeliefConfig)
    cs.store(group="study", name="schema", node=StudyConfig)
