# @package _global_
# Mild stressors: single-stressor losses small enough that C4 can exceed the additive prediction
# (with the paper grid our agent's single losses are 30-90 %, so L2 + L3 > 100 % and no
# configuration can be super-additive). 3 observation x 4 dynamics halves x 4 seeds = 48 jobs.
#   epistrap multirun sweep=mild
defaults:
  - override /hydra/launcher: batched

progress: false
episodes: 8
trace_episodes: 1

hydra:
  sweep:
    dir: multirun/evaluate/mild/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  sweeper:
    params:
      +stressor: combined
      +observation: mask1,noise0_05,noise0_1
      +dynamics: mass1_2,gear0_8,friction0_5,delay1
      seed: 0,1,2,3
