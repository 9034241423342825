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
kappa:
  name: dual_ensemble
  members: 5
  hidden: 64
  t_pre: 300
  clip_c: 5.0
  c_tau: 0.3
  sigma_theta: paper
  mse_dims: observed
  noise_floor: oob
  epochs: 300
  lr: 0.001
  weight_decay: 1.0e-05
  batch_size: 64
  online_lr: 0.001
  online_steps: 1
  online_buffer: 2000
  online_mask_prob: 0.5
  seed: 0
regime:
  name: adaptive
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
experiment:
  name: default
  notes: ''
stressor:
  name: combined
  onset: 50
  observation:
  - kind: mask
    dims: []
    'n': 1
    std: 0.1
    prob: 0.1
    steps: 1
    scale: 1.0
    body: ''
    actuators: []
  dynamics:
  - kind: action_delay
    dims: []
    'n': 1
    std: 0.1
    prob: 0.1
    steps: 1
    scale: 1.0
    body: ''
    actuators: []
  condition: C4
checkpoint: benchmarks/results/adaptive/no_warmup/checkpoint.pt
agent_label: adaptive_no_warmup
conditions:
- C1
- C2
- C3
- C4
episodes: 10
trace_episodes: 10
seed: 0
deterministic: true
progress: false
configuration_id: null
kappa_cache: auto
