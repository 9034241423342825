# `epistrap train-belief`: an amortised factorised belief over theta (docs/belief.md, #20).
defaults:
  - train_belief_schema
  - env: walker2d
  - belief: walker2d
  - _self_
# Top-level fields (seed 0, resume, data, ship, progress): TrainBeliefConfig's defaults
# (epistrap/config/belief.py).

hydra:
  help:
    app_name: epistrap train-belief
    header: |
      epistrap train-belief: collect episodes under a prior p(theta) from a policy mixture and fit
      an amortised factorised belief over theta (docs/belief.md).
      Usage: epistrap train-belief [group=option ...] [key=value ...]   (ship=true: ship it)
  run:
    dir: outputs/train_belief/${env.name}/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
