# `epistrap calibrate` (paper App. B): tau_low / tau_high from kappa under C1 and the single
# halves of a stressor. Every step of every episode is traced.
defaults:
  - calibrate_schema
  - env: walker2d
  - stressor: combined
  - kappa: ensemble
  - regime: passive
  - _self_
  - experiment: default   # last, as in train.yaml: a preset's values win over those above
# Other fields (checkpoint, C1-C4, q_low / q_high 0.95, grid 0.05): CalibrateConfig's defaults
# (epistrap/config/top.py).

episodes: 5
trace_episodes: 5
seed: 1024   # the paper's App. B seed

hydra:
  help:
    app_name: epistrap calibrate
    header: |
      epistrap calibrate: tau_low / tau_high from kappa under C1 and single stressors (paper App. B).
      Usage: epistrap calibrate [group=option ...] [key=value ...]   (README: Commands)
  run:
    dir: outputs/calibrate/${env.name}/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
