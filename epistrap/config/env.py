"""Schemas of the env, stressor and randomize groups (:mod:`epistrap.envs`)."""

from __future__ import annotations

from dataclasses import dataclass, field

from epistrap.contracts import DEFAULT_TAU_HIGH, DEFAULT_TAU_LOW


@dataclass
class RiskConfig:
    """Risk cost R_risk for the safety-constrained agent (#10), read by the trainer and the
    evaluator from the privileged channel (true qpos), never by the policy. Per step
    ``c = max over (height, angle) of clip(1 - distance_to_nearest_bound / margin, 0, 1)``; a fall
    (termination) costs ``fall_cost`` instead (default 1/(1-0.99): never cheaper than staying at
    the bound for the rest of a discounted horizon). Index -1 = the env has no such bound."""

    #: qpos index of the torso height and its healthy range (Walker2d-v5: z in (0.8, 2.0))
    z_index: int = 1
    z_range: list[float] = field(default_factory=lambda: [0.8, 2.0])
    #: margin width below/above a bound where cost rises from 0 to 1 (metres)
    z_margin: float = 0.2
    #: qpos index of the torso pitch angle and its healthy range (Walker2d-v5: |angle| < 1)
    angle_index: int = 2
    angle_range: list[float] = field(default_factory=lambda: [-1.0, 1.0])
    angle_margin: float = 0.3
    fall_cost: float = 100.0


@dataclass
class EnvConfig:
    name: str = "walker2d"
    #: gymnasium id of the nominal MuJoCo env
    gym_id: str = "Walker2d-v5"
    #: observation indices that are joint angles (what `masked` hides, paper Sec. 1.2)
    joint_angle_dims: list[int] = field(default_factory=list)
    #: body whose mass the `mass` stressor scales
    torso_body: str = "torso"
    #: max episode steps (gymnasium's TimeLimit)
    max_episode_steps: int = 1000
    #: regime thresholds calibrated for this env (paper App. B); regime=... may override
    tau_low: float = DEFAULT_TAU_LOW
    tau_high: float = DEFAULT_TAU_HIGH
    #: extra kwargs for gymnasium.make
    make_kwargs: dict = field(default_factory=dict)
    #: risk cost of the safety-constrained agent (privileged; #10)
    risk: RiskConfig = field(default_factory=RiskConfig)


# ---------------------------------------------------------------------- stressor


@dataclass
class ScheduleConfig:
    """When and how strongly a perturbation is in force: a level λ_t, value = nominal + λ_t x
    (target - nominal) (epistrap.envs.schedules). The default is the paper's step at the onset."""

    #: step | ramp | intermittent | drift
    kind: str = "step"
    #: ramp: λ rises linearly from onset to 1 over this many steps (0 = step)
    ramp_steps: int = 0
    #: intermittent: on for on_steps, then off for off_steps, repeating from onset on
    on_steps: int = 50
    off_steps: int = 50
    #: drift: random walk of λ from 1 with N(0, drift_std^2) steps, clipped to drift_bounds
    drift_std: float = 0.05
    drift_bounds: list[float] = field(default_factory=lambda: [0.0, 2.0])


@dataclass
class PerturbationConfig:
    """One perturbation of a stressor half. ``kind`` selects the wrapper; unused fields are ignored.

    observation kinds: mask (dims -> 0), noise (Gaussian, std), drop (each dim -> 0 with prob),
    stuck (dims hold their pre-onset value), obs_delay (observations arrive `steps` late).
    dynamics kinds: action_delay (FIFO of `steps` actions), mass (body mass and inertia x scale),
    friction (all geoms' sliding friction x scale), gear (actuator gear x scale), gravity (x scale).
    """

    kind: str = "mask"
    #: observation indices (mask/noise/drop/stuck); empty = `n` first joint-angle dims or all dims
    dims: list[int] = field(default_factory=list)
    #: how many joint-angle dims to mask when `dims` is empty (mask/stuck)
    n: int = 1
    std: float = 0.1
    prob: float = 0.1
    steps: int = 1
    scale: float = 1.0
    #: body for `mass` (empty = env.torso_body); actuator indices for `gear` (empty = all)
    body: str = ""
    actuators: list[int] = field(default_factory=list)
    #: when it is in force (default: a step at stressor.onset)
    schedule: ScheduleConfig = field(default_factory=ScheduleConfig)


@dataclass
class StressorConfig:
    name: str = "none"
    #: first step index t at which both halves are active (paper: perturbations at t > 50)
    onset: int = 50
    observation: list[PerturbationConfig] = field(default_factory=list)
    dynamics: list[PerturbationConfig] = field(default_factory=list)
    #: which condition `train` applies: C1 none, C2 observation, C3 dynamics, C4 both
    condition: str = "C4"


@dataclass
class RandomPerturbationConfig:
    """One perturbation kind a randomised half may draw: fixed fields plus sampled ranges."""

    kind: str = "mask"
    #: parameter -> [low, high], drawn uniformly per episode (for n/steps: integers, both ends
    #: included)
    ranges: dict[str, list[float]] = field(default_factory=dict)
    #: relative probability of this kind among its half's choices
    weight: float = 1.0
    #: fixed fields passed to the perturbation (as in PerturbationConfig)
    dims: list[int] = field(default_factory=list)
    body: str = ""
    actuators: list[int] = field(default_factory=list)


@dataclass
class RandomizeConfig:
    """Per-episode stressor randomisation for training (domain randomisation, Peng et al. 2018)."""

    name: str = "single"
    #: single: at most one half per episode | joint: each half on independently
    mode: str = "single"
    #: single: P(observation half only), P(dynamics half only); joint: P(half on)
    p_observation: float = 0.3333
    p_dynamics: float = 0.3333
    #: onset step index, uniform in [low, high]
    onset: list[int] = field(default_factory=lambda: [0, 300])
    #: P(the episode's stressor is in force from its first step, onset 0), else the onset is
    #: uniform in ``onset``: a policy that first meets a hard half from the start learns its gait
    #: there, not only as a mid-episode switch (#36). 0 keeps the draws of older runs.
    p_onset_zero: float = 0.0
    observation: list[RandomPerturbationConfig] = field(default_factory=list)
    dynamics: list[RandomPerturbationConfig] = field(default_factory=list)
