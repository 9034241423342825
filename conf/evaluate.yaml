# `epistrap evaluate`: a checkpoint under C1-C4 of one stressor, paired episode seeds, kappa traced.
defaults:
  - evaluate_schema
  - env: walker2d
  - kappa: ensemble
  - regime: passive
  - belief: none
  - _self_
  - experiment: default   # last, as in train.yaml: a preset's values win over those above
# Top-level fields (checkpoint = the nominal agent, C1-C4, 10 episodes, 1 traced, seed 0, greedy
# actions, ...): EvaluateConfig's defaults (epistrap/config/top.py).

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
