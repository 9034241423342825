"""The three top-level schemas: ``epistrap train``, ``evaluate`` and ``calibrate``."""

from __future__ import annotations

from dataclasses import dataclass, field

from epistrap.config.agent import AgentConfig, ExperimentConfig, LoggerConfig
from epistrap.config.belief import BeliefConfig
from epistrap.config.env import EnvConfig, RandomizeConfig, StressorConfig
from epistrap.config.kappa import KappaConfig
from epistrap.config.regime import RegimeConfig


@dataclass
class TrainConfig:
    env: EnvConfig = field(default_factory=EnvConfig)
    agent: AgentConfig = field(default_factory=AgentConfig)
    kappa: KappaConfig = field(default_factory=KappaConfig)
    regime: RegimeConfig = field(default_factory=RegimeConfig)
    experiment: ExperimentConfig = field(default_factory=ExperimentConfig)
    logger: LoggerConfig = field(default_factory=LoggerConfig)
    #: absent (None) = C1 standard; `+stressor=NAME` adds it
    stressor: StressorConfig | None = None
    #: absent (None) = no randomisation; `+randomize=single|joint` draws a stressor per episode
    randomize: RandomizeConfig | None = None
    seed: int = 0
    #: checkpoint.pt to continue from: a path, or a shipped agent's name (resume=nominal)
    resume: str | None = None
    #: show the tqdm progress bar
    progress: bool = True


@dataclass
class EvaluateConfig:
    env: EnvConfig = field(default_factory=EnvConfig)
    kappa: KappaConfig = field(default_factory=lambda: KappaConfig(name="ensemble"))
    regime: RegimeConfig = field(default_factory=RegimeConfig)
    experiment: ExperimentConfig = field(default_factory=ExperimentConfig)
    stressor: StressorConfig | None = None
    #: the named suite level the stressor came from (+suite=graded/easy sets both; none = a
    #: stressor of your own); written to episodes.csv's `suite` column
    suite: str = "none"
    #: a shipped agent by name (nominal, robust_single, robust_joint, adaptive) or a
    #: checkpoint.pt path (default nominal)
    checkpoint: str | None = None
    #: another agent instead of a checkpoint (docs/protocol.md): sb3:MODEL.zip[+STATS.pkl],
    #: torchrl:MODULE.pt or callable:MODULE:FUNCTION; with checkpoint= a one-line error
    agent_source: str | None = None
    #: evaluator-only upper bound (#21): run an RMA teacher checkpoint (trained with
    #: agent.belief_teacher=true) with the true θ's features, from the privileged channel, where
    #: a student reads the belief's; the agent id gets +oracle_theta (the teacher_theta block
    #: of epistrap/policy/inputs.py)
    oracle_theta: bool = False
    #: a belief over θ run beside the agent (belief=walker2d: the shipped one; none: off): its
    #: posterior summary goes to trace.csv, its gap / identification to episodes.csv (#20)
    belief: BeliefConfig = field(default_factory=lambda: BeliefConfig())
    #: the name written to the agent column (default: the shipped name, or ckpt-<sha1 prefix>
    #: of a file, sb3-/torchrl-/callable-<sha1 prefix> of an agent_source)
    agent_label: str | None = None
    #: conditions to run, paired episode seeds across them
    conditions: list[str] = field(default_factory=lambda: ["C1", "C2", "C3", "C4"])
    episodes: int = 10
    #: episodes per condition whose every step goes to trace.csv
    trace_episodes: int = 1
    seed: int = 0
    #: greedy (mean) actions instead of sampling
    deterministic: bool = True
    #: DIS detected from behaviour (epistrap/evaluation/probe.py; kappa=dual_ensemble or
    #: probe_source=theta): reference
    #: actions per step the executed action's information gain is ranked among (0 = off), and
    #: their spread around it (<= 0: uniform over the action box)
    probe_candidates: int = 8
    probe_noise: float = 0.05
    #: the probe's instrument: ensemble (kappa=dual_ensemble's online ensemble, information about
    #: the model) | theta (the information about θ under the belief: needs belief=)
    probe_source: str = "ensemble"
    progress: bool = True
    configuration_id: str | None = None
    #: pre-trained κ estimators cached on disk, keyed by agent, env, κ config, seed (they do not
    #: depend on the stressor): auto ($EPISTRAP_CACHE_DIR/kappa or ~/.cache/epistrap/kappa) |
    #: none | a dir
    kappa_cache: str = "auto"


@dataclass
class CalibrateConfig(EvaluateConfig):
    """`epistrap calibrate` (paper App. B): evaluate's fields plus the threshold rule."""

    #: tau_low just above this quantile of post-onset C1 kappa
    q_low: float = 0.95
    #: tau_high just above this quantile of the most demanding single stressor's kappa
    q_high: float = 0.95
    #: thresholds are rounded up to multiples of grid
    grid: float = 0.05
