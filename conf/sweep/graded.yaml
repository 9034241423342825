# @package _global_
# The graded suite: levels easy, medium, hard (conf/suite/graded/) x 4 seeds = 12 jobs; each
# job runs C1-C4 of one level, so each level reports L2, L3, L4 and S (README, Suites).
#   epistrap multirun sweep=graded
#   epistrap multirun sweep=graded checkpoint=nominal,robust_single agent_source=...   (one agent each run)
defaults:
  - override /hydra/launcher: batched

progress: false
episodes: 8
trace_episodes: 1

hydra:
  sweep:
    dir: multirun/evaluate/graded/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  sweeper:
    params:
      +suite: graded/easy,graded/medium,graded/hard
      seed: 0,1,2,3
