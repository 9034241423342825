env:
  name: walker2d
  gym_id: Walker2d-v5
  joint_angle_dims:
  - 2
  - 3
  - 4
  - 5
  - 6
  - 7
  torso_body: torso
  max_episode_steps: 1000
  tau_low: 0.2
  tau_high: 0.5
  make_kwargs: {}
  risk:
    z_index: 1
    z_range:
    - 0.8
    - 2.0
    z_margin: 0.2
    angle_index: 2
    angle_range:
    - -1.0
    - 1.0
    angle_margin: 0.3
    fall_cost: 100.0
agent:
  name: lstm_ppo
  trainer: ppo_distil
  recurrent: true
  memory: lstm
  lstm_hidden: 64
  mlp_hidden:
  - 64
  - 64
  total_frames: 20000000
  num_envs: 32
  rollout_len: 128
  seq_len: 16
  epochs: 10
  num_minibatches: 8
  lr: 0.0006
  anneal_lr: true
  gamma: 0.995
  lmbda: 0.95
  clip_epsilon: 0.2
  entropy_coeff: 0.0
  critic_coeff: 0.5
  max_grad_norm: 0.5
  impl: fused
  prev_action: true
  belief_input: ''
  belief_teacher: false
  inputs: []
  norm_features: true
  zero_features: false
  widen_inputs: false
  smooth_coeff: 1.0
  fall_penalty: 200.0
  normalize_obs: true
  scale_rewards: true
  init_log_std: -0.5
  checkpoint_interval: 500000
  keep_checkpoints: true
  vector: sync
  collector: lean
  lag_correction: none
  device: cpu
  torch_threads: 1
  maxinfo:
    ig_members: 5
    ig_hidden: 128
    ig_lr: 0.001
    ig_steps: 20
    ig_batch: 256
    ig_buffer: 50000
    kappa_refit_every: 25
    kappa_t_pre: 3000
    kappa_epochs: 40
    cost_critic_coeff: 0.5
    pid_every: 10
    constraint_warmup_frames: 0
    pid_kp: 0.1
    pid_ki: 0.01
    pid_kd: 0.01
    pid_d_delay: 10
    pid_ema: 0.95
    lambda_init: 0.001
    lambda_max: 100.0
    cost_horizon: 1000
  sac:
    history: 4
    hidden:
    - 256
    - 256
    batch_size: 256
    buffer_size: 300000
    learning_starts: 10000
    utd: 1.0
    tau: 0.005
    alpha_init: 1.0
  distil:
    expert: /work/runs/ckpt/gear_sensing.pt
    coeff: 3.0
    gear_below: 0.75
    after_steps: 10
    other_expert: /work/runs/ckpt/gear_sensing.pt
    other_coeff: 1.0
    other_on: sensing
kappa:
  name: none
  members: 5
  hidden: 64
  t_pre: 300
  clip_c: 5.0
  c_tau: 0.3
  sigma_theta: paper
  mse_dims: observed
  noise_floor: oob
  holdout_frac: 0.3
  standardise: moments
  epochs: 300
  lr: 0.001
  weight_decay: 1.0e-05
  batch_size: 64
  online_lr: 0.001
  online_steps: 1
  online_buffer: 2000
  online_mask_prob: 0.5
  seed: 0
  sigma_s: told
  sigma_theta_source: ensemble
regime:
  name: passive
  tau_low: null
  tau_high: null
  alpha_schedule: linear
  alpha_max: 1.0
  alpha_target: 0.5
  alpha_lr: 0.05
  delta_max: 0.2
  delta_min: 0.05
  dis_candidates: 8
  dis_noise: 0.3
  limp_scale: 0.8
  dis_score: ensemble
  dis_trigger: kappa
  dis_uncertainty: 0.2
  dis_theta_samples: 16
  theta_model: walker2d
  dis_min_gain: 0.0
experiment:
  name: sensing_anchor_heavy
  notes: ''
logger:
  backend: csv
  project: epistrap
  log_interval: 1
stressor: null
randomize:
  name: paper_hard_heavy
  mode: single
  p_observation: 0.3
  p_dynamics: 0.5
  onset:
  - 0
  - 300
  p_onset_zero: 0.0
  observation:
  - kind: mask
    ranges:
      'n':
      - 1.0
      - 6.0
    weight: 3.0
    dims: []
    body: ''
    actuators: []
  - kind: noise
    ranges:
      std:
      - 0.0
      - 0.1
    weight: 1.0
    dims: []
    body: ''
    actuators: []
  dynamics:
  - kind: action_delay
    ranges:
      steps:
      - 1.0
      - 2.0
    weight: 2.0
    dims: []
    body: ''
    actuators: []
  - kind: action_delay
    ranges:
      steps:
      - 3.0
      - 3.0
    weight: 1.5
    dims: []
    body: ''
    actuators: []
  - kind: mass
    ranges:
      scale:
      - 1.4
      - 2.2
    weight: 3.0
    dims: []
    body: ''
    actuators: []
  - kind: friction
    ranges:
      scale:
      - 0.3
      - 1.5
    weight: 0.5
    dims: []
    body: ''
    actuators: []
  - kind: gear
    ranges:
      scale:
      - 0.5
      - 0.8
    weight: 6.0
    dims: []
    body: ''
    actuators: []
seed: 0
resume: /work/runs/sensing_anchor_heavy_s0/checkpoint.pt
progress: false
