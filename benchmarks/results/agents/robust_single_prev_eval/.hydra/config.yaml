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
kappa:
  name: ensemble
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
  name: passive
  tau_low: null
  tau_high: null
  alpha_max: 1.0
  delta_max: 1.0
  delta_min: 0.1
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
checkpoint: benchmarks/results/robust_single_prev
agent_label: null
conditions:
- C1
- C2
- C3
- C4
episodes: 10
trace_episodes: 1
seed: 0
deterministic: true
progress: false
configuration_id: null
kappa_cache: auto
