"""Schema of the study group (``conf/study/NAME.yaml``, ``epistrap study NAME``; #37)."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class RecipeConfig:
    """A training recipe: ``epistrap train`` with ``overrides``, once per seed in ``seeds``."""

    name: str = "???"
    #: epistrap train overrides (experiment=..., agent.total_frames=..., +randomize=...)
    overrides: list[str] = field(default_factory=list)
    seeds: list[int] = field(default_factory=lambda: [0])
    #: which checkpoint of a run is evaluated: last (its final checkpoint.pt) | rule (epistrap
    #: ship's selection rule over the checkpoints it kept, every agent.checkpoint_interval) |
    #: halves (the same choice by each checkpoint's worst single half of the paper grid)
    select: str = "last"
    #: the rules' bar on validation R_C1 (a checkpoint below it is not eligible); None = epistrap
    #: ship's 3,000. Only with select: rule | halves
    min_r_c1: float | None = None
    #: an earlier recipe this one continues, seed by seed: each seed's run starts from that
    #: recipe's final checkpoint.pt of the same seed (resume=), and ``{after}`` in overrides
    #: reads its path (agent.distil.expert={after}); "" = from scratch. A staged recipe — a
    #: specialist, then widened — is one study, its stages chained by key
    after: str = ""


@dataclass
class SweepConfig:
    """A grid or suite every agent of the study is evaluated on (``epistrap multirun``)."""

    name: str = "???"
    #: epistrap multirun overrides (sweep=paper, episodes=8, +suite=..., regime=adaptive ...)
    overrides: list[str] = field(default_factory=list)
    #: appended to each agent's family name in its label (".dis": adaptive.dis@0), so the
    #: analysis keeps the run-time variant a family of its own
    label_suffix: str = ""
    #: evaluate only these agents (labels or family names) here; empty = every agent
    agents: list[str] = field(default_factory=list)
    #: sweeps with the same analysis name are analysed together (one analysis dir: families
    #: side by side, probabilities of improvement across them); "" = this sweep's name
    analysis: str = ""


@dataclass
class StudyConfig:
    name: str = "???"
    #: where every stage writes (outside the package); relative to the working directory
    dir: str = "outputs/study/${name}"
    #: shipped agents: NAME (its default seed), NAME@SEED, or NAME@* (every shipped seed)
    shipped: list[str] = field(default_factory=list)
    recipes: list[RecipeConfig] = field(default_factory=list)
    #: foreign agents: agent_source= values (sb3:model.zip, callable:module:function)
    sources: list[str] = field(default_factory=list)
    #: other checkpoints by the label they are analysed under (passive_lstm@0: path/to/ckpt.pt)
    checkpoints: dict[str, str] = field(default_factory=dict)
    sweeps: list[SweepConfig] = field(default_factory=list)
    #: local (one job after another on this machine) | submitit_local | submitit_slurm (every
    #: training seed a submitit job; every sweep shard a job of hydra/launcher=submitit_*)
    launcher: str = "local"
    #: submitit / hydra.launcher settings for those engines (timeout_min=60, partition=cpu ...)
    launcher_overrides: list[str] = field(default_factory=list)
    #: bootstrap resamples of the analysis
    n_boot: int = 2000
