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

from dataclasses import dataclass, field

from hydra.core.config_store import ConfigStore

from epistrap.contracts import DEFAULT_TAU_HIGH, DEFAULT_TAU_LOW

# --------------------------------------------------------------------------- env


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
    observation: list[RandomPerturbationConfig] = field(default_factory=list)
    dynamics: list[RandomPerturbationConfig] = field(default_factory=list)


# ------------------------------------------------------------------------- kappa


@dataclass
class KappaConfig:
    """Compound Uncertainty Coefficient estimator (paper Sec. 2.2, Eqs. MSE_ensemble..sigma_s)."""

    #: none | ensemble (frozen, paper) | dual_ensemble (frozen + online, paper Sec. 5.1)
    name: str = "none"
    #: ensemble size M
    members: int = 5
    #: hidden width of each two-layer MLP member
    hidden: int = 64
    #: baseline (C1) transitions collected for pre-training, T_pre
    t_pre: int = 300
    #: z-score clip ceiling C
    clip_c: float = 5.0
    #: delay scaling coefficient c_tau
    c_tau: float = 0.3
    #: what σ_θ standardises (kappa/estimator.py::per_dim_score): paper (squared error, the
    #: default) | nll (Gaussian NLL of Δo under mean/log-variance members trained with NLL: noise
    #: the members predict is not surprise) | epistemic (member disagreement, MaxInfoRL's IG)
    sigma_theta: str = "paper"
    #: dims entering MSE_t: observed (masked dims excluded) | all (paper's literal formula)
    mse_dims: str = "observed"
    #: how mu0/sigma0 are measured on the buffer: oob (out-of-bag members, default) | in_bag
    #: (literal) | holdout (members fit the first 1 - holdout_frac of the buffer, mu0/sigma0 come
    #: from the rest, scored by every member: an honest floor for the epistemic variant too)
    noise_floor: str = "oob"
    holdout_frac: float = 0.3
    #: how σ_θ's z-score is formed from the buffer's scores: moments (mean / std, Eq. sigma_theta,
    #: the default) | robust (median / 1.4826·MAD: heavy-tailed scores such as the NLL's)
    standardise: str = "moments"
    epochs: int = 300
    lr: float = 1e-3
    weight_decay: float = 1e-5
    batch_size: int = 64
    #: dual_ensemble only: online ensemble learning rate and gradient steps per update
    online_lr: float = 1e-3
    online_steps: int = 1
    online_buffer: int = 2000
    #: dual_ensemble only: probability that a transition enters member m's bootstrap
    #: (Bernoulli mask)
    online_mask_prob: float = 0.5
    seed: int = 0
    #: where σ_s's masked set |M_t| and delay τ_t come from (Eq. sigma_s): told (the stressor
    #: description, the paper's reading) | measured (the belief's sensor and delay heads: needs
    #: belief=..., epistrap.belief.metrics.measured_sigma_s_inputs)
    sigma_s: str = "told"
    #: where σ_θ comes from: ensemble (the ensemble's standardised error, Eq. sigma_theta) |
    #: belief (1 - P(nominal) of the belief: needs belief=...)
    sigma_theta_source: str = "ensemble"


# ------------------------------------------------------------------------ regime


@dataclass
class RegimeConfig:
    """Regime selector (paper Table 1): Low kappa < tau_low <= Transition <= tau_high < High."""

    #: passive: regimes are computed and logged, not acted on | adaptive: at run time High ->
    #: Dynamics Information-Seeking in limp mode, Transition -> a milder DIS, Low -> the policy
    name: str = "passive"
    #: null = take the env's calibrated thresholds
    tau_low: float | None = None
    tau_high: float | None = None
    #: MaxInfoRL weight alpha(kappa) (MaxInfo-PPO's training reward): linear | sigmoid ramp
    #: from 0 at tau_low to alpha_max at tau_high, or auto (kappa-free, tuned to alpha_target)
    alpha_schedule: str = "linear"
    alpha_max: float = 1.0
    #: auto only: target mean normalised IG per step and the log-alpha step size
    alpha_target: float = 0.5
    alpha_lr: float = 0.05
    #: per-step safety budget delta(kappa) of E[R_risk - delta(kappa)] <= 0: delta_max in Low,
    #: delta_min in High, the same ramp in between (cost units of env.risk)
    delta_max: float = 0.2
    delta_min: float = 0.05
    #: adaptive only: K candidate actions (the policy's + K-1 Gaussian perturbations of std
    #: dis_noise) scored by the online ensemble's expected IG; High scales the chosen action by
    #: limp_scale; Transition uses noise dis_noise/2 and full scale
    dis_candidates: int = 8
    dis_noise: float = 0.3
    limp_scale: float = 0.8
    #: adaptive only: what scores the candidates: ensemble (the online ensemble's disagreement
    #: about Δo, Sec. 5.1) | theta (the information about θ of o_{t+1} under the belief: a
    #: θ-conditioned model over posterior samples; needs belief=; epistrap/regime/dis_theta.py)
    dis_score: str = "ensemble"
    #: adaptive only: when DIS acts: kappa (the previous step's regime outside Low) | belief (the
    #: belief is unsure of the dynamics kind, 1 - max P(kind) > dis_uncertainty; stops once sure)
    dis_trigger: str = "kappa"
    dis_uncertainty: float = 0.2
    #: dis_score=theta: θ samples per step, and the θ model (a shipped belief's name: its
    #: theta_model.pt, or a file from benchmarks/belief/theta_model.py)
    dis_theta_samples: int = 16
    theta_model: str = "walker2d"
    #: dis_score=theta: act only where the best candidate's expected information about θ exceeds
    #: that of the policy's own action by more than this (nats; the flag `dis` then marks only
    #: the replaced steps); 0 = always the best candidate (the first design)
    dis_min_gain: float = 0.0


# ------------------------------------------------------------------------- agent


@dataclass
class MaxInfoConfig:
    """MaxInfo-PPO (#10): PPO on R_task + alpha(kappa) IG under E[R_risk - delta(kappa)] <= 0."""

    #: online probabilistic ensemble (MaxInfoRL's IG): members, width, AdamW lr, gradient steps
    #: per batch, minibatch rows, replay rows
    ig_members: int = 5
    ig_hidden: int = 128
    ig_lr: float = 1.0e-3
    ig_steps: int = 20
    ig_batch: int = 256
    ig_buffer: int = 50000
    #: training-time kappa: re-fit the frozen ensemble every N batches on the latest
    #: kappa_t_pre nominal (pre-onset or stressor-free) transitions, kappa_epochs epochs. More
    #: than evaluate's T_pre = 300: a sampling policy visits far more states than a greedy one
    #: (with 300, a third of training steps sat in High; README, Adaptive Safety Architecture)
    kappa_refit_every: int = 25
    kappa_t_pre: int = 3000
    kappa_epochs: int = 40
    #: cost critic (an MLP on the normalised observation; its own GAE with the agent's gamma, lmbda)
    cost_critic_coeff: float = 0.5
    #: batches per lambda update (10 x 2048 frames ~ OmniSafe's 20k-step epoch)
    pid_every: int = 10
    #: frames before the first lambda update (lambda stays lambda_init): lets the agent learn to
    #: move before the constraint bites (0 = from the start, OmniSafe's behaviour)
    constraint_warmup_frames: int = 0
    #: PID Lagrangian (Stooke et al. 2020; OmniSafe CPPOPID defaults). The error is the mean of
    #: (c_t - delta(kappa_t)) over the last pid_every batches, per cost_horizon steps
    #: (per-episode units, as OmniSafe's)
    pid_kp: float = 0.1
    pid_ki: float = 0.01
    pid_kd: float = 0.01
    pid_d_delay: int = 10
    pid_ema: float = 0.95
    lambda_init: float = 0.001
    lambda_max: float = 100.0
    cost_horizon: int = 1000


@dataclass
class AgentConfig:
    """PPO hyper-parameters (CleanRL-style names; TorchRL 0.14 ClipPPOLoss/GAE underneath)."""

    name: str = "lstm_ppo"
    #: trainer class by registered name (epistrap.agents.trainer.TRAINERS); variants register theirs
    trainer: str = "ppo"
    #: recurrent policy and critic, or plain MLPs
    recurrent: bool = True
    #: recurrent memory by registered name (epistrap.agents.networks.MEMORIES)
    memory: str = "lstm"
    #: hidden size of the memory (LSTM, GRU or LRU; the name predates GRU and is kept for old
    #: checkpoints)
    lstm_hidden: int = 64
    mlp_hidden: list[int] = field(default_factory=lambda: [64, 64])
    #: total environment frames to train for
    total_frames: int = 1_000_000
    #: parallel envs in the vectorised env; frames per batch = num_envs * rollout_len (32 x 64 =
    #: 2048; 2x the envs per policy step halves the policy's overhead per frame)
    num_envs: int = 32
    rollout_len: int = 64
    #: training sequences are chunks of seq_len steps (LSTM state at a chunk start = the stored one)
    seq_len: int = 16
    #: PPO epochs over each batch and minibatches per epoch
    epochs: int = 10
    num_minibatches: int = 8
    #: Adam learning rate, 2x CleanRL's 3e-4: our minibatches are 4x larger (2048 / 8 = 256
    #: frames), so there are fewer steps per batch (mlp_ppo keeps 3e-4)
    lr: float = 6e-4
    anneal_lr: bool = True
    gamma: float = 0.99
    lmbda: float = 0.95
    clip_epsilon: float = 0.2
    entropy_coeff: float = 0.0
    critic_coeff: float = 0.5
    max_grad_norm: float = 0.5
    #: fused: the update and the collection policy computed on the torch modules
    #: (epistrap.agents.fused: ClipPPOLoss's and the TorchRL policy's numbers at a fraction of the
    #: overhead) | torchrl: ClipPPOLoss and the TensorDictSequential policy themselves
    impl: str = "fused"
    #: append the previous action (zeros at an episode start) to the policy's and critic's input:
    #: under an action delay the state includes the last actions, which a sampling policy cannot
    #: recover from observations (RMA, RL²); evaluate feeds the actor the same
    prev_action: bool = False
    #: a frozen belief over θ whose posterior summary the policy also reads (#21; RMA's recipe;
    #: epistrap.belief.conditioning): a shipped belief name (walker2d) or a belief.pt; "" = off
    belief_input: str = ""
    #: training-only (RMA's phase 1, epistrap.belief.teacher): the policy reads the *true* θ in
    #: belief_input's feature format instead of the belief's posterior; a teacher checkpoint
    #: cannot be evaluated: resume it with belief_teacher=false to fine-tune onto the belief
    belief_teacher: bool = False
    #: the belief's (or teacher's) feature columns through the running observation normaliser
    #: (true, as before) or as they are (false: they are already O(1); a column that is rarely
    #: non-zero gets a tiny running std, so its rare value lands on the ±10 clip)
    norm_features: bool = True
    #: from scratch: the weights that read the feature columns start at zero, so the fresh
    #: policy first learns as one without them (widen_inputs's start without a checkpoint;
    #: epistrap.agents.widen.zero_feature_inputs); a resume keeps the checkpoint's weights
    zero_features: bool = False
    #: with resume=: the checkpoint's policy may read fewer inputs (e.g. robust_single without
    #: the belief): its weights for them are kept, the new inputs (appended at the end) start at
    #: zero weight, so the run starts from the old policy's behaviour (epistrap.agents.widen)
    widen_inputs: bool = False
    #: λ_T of CAPS's temporal smoothness term (epistrap.agents.smoothness): λ_T · mean squared
    #: step-to-step change of the policy's mean action, added to the PPO loss (recurrent agents;
    #: 0 = off, the paper's PPO). In robust_single's recipe it bought robustness to a masked angle
    smooth_coeff: float = 0.0
    #: subtracted from the reward at every termination (a fall; never at a time-limit truncation),
    #: before reward scaling; 0 = off (the paper's reward). Logged returns stay the env's own
    fall_penalty: float = 0.0
    #: running observation normaliser (VecNormV2) and reward scaling
    normalize_obs: bool = True
    scale_rewards: bool = True
    #: initial log-std of the Gaussian policy
    init_log_std: float = -0.5
    #: checkpoint every N frames (0 = only at the end)
    checkpoint_interval: int = 100_000
    #: also keep every interval checkpoint as checkpoints/frames_<N>.pt (the candidates that
    #: `epistrap ship --select` / benchmarks/select_checkpoint.py score); false = only the latest
    keep_checkpoints: bool = False
    #: vectorised env kind: sync (all envs in one process) | async (one process per env)
    vector: str = "sync"
    #: sync: collect then update in one process (bit-reproducible) | async: a worker process
    #: collects batch k+1 while the trainer updates on batch k (uses both cores; the data is one
    #: policy version old, which PPO's importance ratio accounts for; not bit-reproducible)
    collector: str = "sync"
    device: str = "cpu"
    #: torch intra-op threads (0 = torch default)
    torch_threads: int = 1
    #: MaxInfo-PPO only (agent=maxinfo_ppo)
    maxinfo: MaxInfoConfig = field(default_factory=lambda: MaxInfoConfig())


@dataclass
class LoggerConfig:
    #: csv | tensorboard | wandb | mlflow (TorchRL loggers)
    backend: str = "csv"
    project: str = "epistrap"
    #: log a row every N collector batches
    log_interval: int = 1


@dataclass
class ExperimentConfig:
    name: str = "default"
    notes: str = ""


# --------------------------------------------------------------------------- top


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
    #: a student reads the belief's; the agent id gets +oracle_theta (epistrap/agents/oracle.py)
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


# ------------------------------------------------------------------------ belief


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
