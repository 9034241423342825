# `epistrap evaluate`: a checkpoint under C1-C4 of one stressor, paired episode seeds, kappa traced.
defaults:
  - evaluate_schema
  - env: walker2d
  - kappa: ensemble
  - regime: passive
  - experiment: default
  - _self_

checkpoint: null
conditions: [C1, C2, C3, C4]
episodes: 10
trace_episodes: 1
seed: 0
deterministic: true
progress: true

hydra:
  help:
    app_name: epistrap evaluate
    header: |
      epistrap evaluate: a checkpoint under C1-C4 of a stressor, paired episode seeds, kappa traced.
      Usage: epistrap evaluate [group=option ...] [key=value ...]   (README: Commands)
  run:
    dir: outputs/evaluate/${env.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/evaluate/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
