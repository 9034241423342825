"""Schemas of the agent group, and the logger and experiment fields of `epistrap train`."""

from __future__ import annotations

from dataclasses import dataclass, field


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
class SACConfig:
    """The off-policy learner (agent=sac, epistrap.rl.sac): SAC on TorchRL's SACLoss over a
    history window. Defaults: SB3 / RL Zoo's SAC for MuJoCo, but the buffer (300k, not 1M)."""

    #: the state: the last N agent inputs (observation, + previous action with
    #: agent.prev_action), zeros before an episode's first step; 1 = the observation alone
    history: int = 4
    #: the actor's and each Q network's hidden layers (ReLU)
    hidden: list[int] = field(default_factory=lambda: [256, 256])
    batch_size: int = 256
    buffer_size: int = 300_000
    #: uniform random actions (and no gradient step) for the first N frames
    learning_starts: int = 10_000
    #: gradient steps per env frame (update-to-data ratio)
    utd: float = 1.0
    #: Polyak step of the target Q networks
    tau: float = 0.005
    #: initial entropy temperature α (tuned towards the target entropy −act_dim)
    alpha_init: float = 1.0


@dataclass
class DistilConfig:
    """Distilling a specialist into the randomised policy (agent.trainer=ppo_distil,
    epistrap.rl.distil, #36): beside the PPO loss, coeff x the mean squared gap between the
    policy's greedy action and the expert's on the steps the expert is for."""

    #: the expert's checkpoint.pt (a PPO policy on the learner's inputs or a leading part of
    #: them, e.g. one trained on gear x0.6 alone); required with trainer=ppo_distil
    expert: str = ""
    #: weight of the behaviour-cloning term beside the PPO loss
    coeff: float = 1.0
    #: the expert's steps: some actuator's gear at most this ratio of nominal (in force) ...
    gear_below: float = 0.75
    #: ... past the shift's first after_steps steps (0: from its first step)
    after_steps: int = 0
    #: a second expert for the steps with no gear shift in force (e.g. a randomised policy that
    #: walks the masks and delays, or the starting policy itself: an anchor against forgetting);
    #: empty: PPO alone there
    other_expert: str = ""
    #: weight of the second expert's cloning term
    other_coeff: float = 1.0
    #: the second expert's steps: unshifted (no gear shift in force) | sensing (those of them
    #: with an observation stressor or an action delay in force, past the first after_steps)
    other_on: str = "unshifted"


@dataclass
class AgentConfig:
    """PPO hyper-parameters (CleanRL-style names; TorchRL 0.14 ClipPPOLoss/GAE underneath)."""

    name: str = "lstm_ppo"
    #: trainer class by registered name (epistrap.rl.registry.TRAINERS); variants register theirs
    trainer: str = "ppo"
    #: recurrent policy and critic, or plain MLPs
    recurrent: bool = True
    #: recurrent memory by registered name (epistrap.policy.networks.MEMORIES)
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
    #: (epistrap.rl.fused: ClipPPOLoss's and the TorchRL policy's numbers at a fraction of the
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
    #: more blocks the policy reads after the observation, previous action and belief, in
    #: order: names registered with epistrap.policy.inputs.register_input (issue #39)
    inputs: list[str] = field(default_factory=list)
    #: the belief's (or teacher's) feature columns through the running observation normaliser
    #: (true, as before) or as they are (false: they are already O(1); a column that is rarely
    #: non-zero gets a tiny running std, so its rare value lands on the ±10 clip)
    norm_features: bool = True
    #: from scratch: the weights that read the feature columns start at zero, so the fresh
    #: policy first learns as one without them (widen_inputs's start without a checkpoint;
    #: epistrap.policy.widen.zero_feature_inputs); a resume keeps the checkpoint's weights
    zero_features: bool = False
    #: with resume=: the checkpoint's policy may read fewer inputs (e.g. robust_single without
    #: the belief): its weights for them are kept, the new inputs (appended at the end) start at
    #: zero weight, so the run starts from the old policy's behaviour (epistrap.policy.widen)
    widen_inputs: bool = False
    #: λ_T of CAPS's temporal smoothness term (epistrap.rl.smoothness): λ_T · mean squared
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
    #: policy version old, which PPO's importance ratio accounts for; not bit-reproducible) |
    #: lean / lean_sync: the same two layouts without TorchRL's env and collector plumbing
    #: (agents/lean_collector.py; LSTM, GRU and MLP agents on the fused loss)
    collector: str = "sync"
    #: none (the paper's PPO: ratio and clip against the policy that collected the data) |
    #: decoupled (Hilton et al. 2021: clip against the policy at the update's start, the data's
    #: staleness importance-weighted; for collector=async, whose data is one update old; the
    #: train log's kl_lag shows how far)
    lag_correction: str = "none"
    device: str = "cpu"
    #: torch intra-op threads (0 = torch default)
    torch_threads: int = 1
    #: MaxInfo-PPO only (agent=maxinfo_ppo)
    maxinfo: MaxInfoConfig = field(default_factory=lambda: MaxInfoConfig())
    #: the off-policy learner only (agent=sac)
    sac: SACConfig = field(default_factory=lambda: SACConfig())
    #: the distilling trainer only (agent.trainer=ppo_distil)
    distil: DistilConfig = field(default_factory=lambda: DistilConfig())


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
