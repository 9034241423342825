"""Schemas of the belief group and ``epistrap train-belief`` (:mod:`epistrap.belief`)."""

from __future__ import annotations

from dataclasses import dataclass, field

from epistrap.config.env import EnvConfig, RandomizeConfig


@dataclass
class BeliefPolicyConfig:
    """One behaviour of the belief's training mixture."""

    #: a shipped agent (nominal, robust_single, ...) acting greedily, or random (uniform actions)
    name: str = "nominal"
    #: relative probability of this behaviour per episode
    weight: float = 1.0


def _belief_policies() -> list[BeliefPolicyConfig]:
    return [
        BeliefPolicyConfig("nominal", 0.3),
        BeliefPolicyConfig("robust_single", 0.3),
        BeliefPolicyConfig("robust_joint", 0.3),
        BeliefPolicyConfig("random", 0.1),
    ]


@dataclass
class BeliefConfig:
    """Amortised factorised belief over θ (#20; paper Sec. 5.1-5.3, docs/belief.md)."""

    #: none (no belief) | the option's name (walker2d: the shipped one)
    name: str = "none"
    #: the belief others load: a shipped name (walker2d), a belief.pt or run dir; null = none
    checkpoint: str | None = None
    #: output heads (epistrap.belief.spec.HEADS): dyn_kind (required), delay, scale, obs_kind,
    #: hidden
    heads: list[str] = field(
        default_factory=lambda: ["dyn_kind", "delay", "scale", "obs_kind", "hidden"]
    )
    #: GRU width; Gaussian components per scale head (1 = one Gaussian on log-scale)
    hidden: int = 128
    scale_components: int = 1
    #: input features (epistrap/belief/features.py): past actions a_{t-1..t-L}, o_t - o_{t-1},
    #: per-dim exact-zero flags
    action_lags: int = 4
    delta_features: bool = True
    zero_flags: bool = True
    #: innovation features: residuals of a frozen nominal one-step model for each action lag
    #: (epistrap/belief/nominal.py; needs delta_features and action_lags >= 1)
    residuals: bool = False
    #: the nominal model: hidden width of its two layers, epochs of its fit (stage 1)
    nominal_width: int = 128
    nominal_epochs: int = 8
    #: the nominal model reads which dims read exactly 0 and is fit with the data's hidden-dim
    #: patterns dropped at random, so a masked sensor does not spoil the other dims' residuals
    nominal_masks: bool = False
    #: p(theta): the randomize distribution episodes are drawn from (+randomize=NAME replaces it)
    prior: RandomizeConfig = field(default_factory=RandomizeConfig)
    #: training data: rows (env steps, whole episodes), envs in lockstep, behaviour mixture and
    #: Gaussian action-noise stds (one drawn per episode)
    data_steps: int = 400_000
    envs: int = 16
    policies: list[BeliefPolicyConfig] = field(default_factory=_belief_policies)
    action_noise: list[float] = field(default_factory=lambda: [0.0, 0.1, 0.3])
    #: fraction of episodes held out for validation
    val_frac: float = 0.1
    #: truncated BPTT: passes over the data, episodes per batch, steps per chunk (one update)
    epochs: int = 20
    batch_episodes: int = 32
    chunk: int = 100
    lr: float = 1.0e-3
    #: linear decay of lr to 10 % over the run
    lr_decay: bool = True
    weight_decay: float = 0.0
    max_grad_norm: float = 1.0
    #: train_state.pt every N updates; a belief_log.csv row (validation) every N updates
    checkpoint_every: int = 500
    eval_every: int = 250
    #: ship the weights of the logged step with the lowest validation NLL (false: the last)
    select_best: bool = False
    torch_threads: int = 1


@dataclass
class TrainBeliefConfig:
    env: EnvConfig = field(default_factory=EnvConfig)
    belief: BeliefConfig = field(default_factory=BeliefConfig)
    #: absent = belief.prior; `+randomize=NAME` trains under that distribution instead
    randomize: RandomizeConfig | None = None
    seed: int = 0
    #: a train-belief run dir (or its train_state.pt) to continue from
    resume: str | None = None
    #: a data.npz (or the run dir holding it) to train on instead of collecting
    data: str | None = None
    #: copy the result into epistrap/assets/<belief.name>_belief/
    ship: bool = False
    progress: bool = True
