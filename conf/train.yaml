# `epistrap train`: LSTM-PPO on a (stressed) MuJoCo env. Stressor is opt-in: `+stressor=NAME`.
defaults:
  - train_schema
  - env: walker2d
  - agent: lstm_ppo
  - kappa: none
  - regime: passive
  - _self_
  - experiment: default   # last: a preset's values (seed, agent.*, ...) win over those above
# Top-level fields (seed 0, resume, progress, logger): TrainConfig's defaults (epistrap/config/top.py).

hydra:
  help:
    app_name: epistrap train
    header: |
      epistrap train: (LSTM/GRU/LRU-)PPO on a MuJoCo env, optionally under a stressor (+stressor=NAME;
      absent = C1) or a stressor drawn per episode (+randomize=single|joint).
      Usage: epistrap train [group=option ...] [key=value ...]   (README: Commands; docs/architecture.md)
  run:
    dir: outputs/train/${env.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/train/${env.name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
