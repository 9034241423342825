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
belief:
  name: walker2d
  checkpoint: null
  heads:
  - dyn_kind
  - delay
  - scale
  - obs_kind
  - hidden
  hidden: 128
  scale_components: 1
  action_lags: 4
  delta_features: true
  zero_flags: true
  residuals: true
  nominal_width: 256
  nominal_epochs: 30
  nominal_masks: true
  prior:
    name: belief_walker2d
    mode: joint
    p_observation: 0.5
    p_dynamics: 0.6
    onset:
    - 0
    - 200
    observation:
    - kind: mask
      ranges:
        'n':
        - 1.0
        - 6.0
      weight: 2.0
      dims: []
      body: ''
      actuators: []
    - kind: noise
      ranges:
        std:
        - 0.02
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
        - 3.0
      weight: 1.0
      dims: []
      body: ''
      actuators: []
    - kind: mass
      ranges:
        scale:
        - 0.5
        - 0.85
      weight: 0.4
      dims: []
      body: ''
      actuators: []
    - kind: mass
      ranges:
        scale:
        - 1.15
        - 2.0
      weight: 0.6
      dims: []
      body: ''
      actuators: []
    - kind: friction
      ranges:
        scale:
        - 0.3
        - 0.7
      weight: 1.0
      dims: []
      body: ''
      actuators: []
    - kind: gear
      ranges:
        scale:
        - 0.5
        - 0.85
      weight: 1.0
      dims: []
      body: ''
      actuators: []
  data_steps: 800000
  envs: 16
  policies:
  - name: nominal
    weight: 0.3
  - name: robust_single
    weight: 0.3
  - name: robust_joint
    weight: 0.3
  - name: random
    weight: 0.1
  - name: belief_rma_zero
    weight: 0.1
  - name: belief_rma_zero@1
    weight: 0.1
  - name: belief_rma_zero@2
    weight: 0.1
  action_noise:
  - 0.0
  - 0.1
  - 0.3
  val_frac: 0.1
  epochs: 30
  batch_episodes: 32
  chunk: 100
  lr: 0.001
  lr_decay: true
  weight_decay: 0.0
  max_grad_norm: 1.0
  checkpoint_every: 500
  eval_every: 250
  select_best: true
  torch_threads: 1
randomize: null
seed: 0
resume: null
data: null
ship: false
progress: true
