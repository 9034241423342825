# @package _global_
# A 4-configuration smoke sweep (2 observation x 2 dynamics halves x 1 seed) for tests and demos:
#   epistrap multirun sweep=tiny episodes=2 env.max_episode_steps=200
# batched launcher (epistrap multirun --help): one worker per core (hydra.launcher.n_jobs=N to
# change), chunks of hydra.launcher.batch_jobs=30 jobs stepped in lockstep
defaults:
  - override /hydra/launcher: batched

progress: false

hydra:
  sweep:
    dir: multirun/evaluate/tiny/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  sweeper:
    params:
      +stressor: combined
      +observation: mask1,mask2
      +dynamics: delay1,mass1_5
      seed: "0"
