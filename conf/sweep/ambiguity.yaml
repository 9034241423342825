# @package _global_
# The ambiguity suite (paper Sec. 5.4 item 1): 7 pairs of a masked joint-angle set and a
# dynamics shift whose effects the shipped belief confuses (conf/suite/ambiguity/, chosen by
# benchmarks/suites/ambiguity_choice.py) x 4 seeds = 28 jobs.
#   epistrap multirun sweep=ambiguity belief=walker2d
defaults:
  - override /hydra/launcher: batched

progress: false
episodes: 8
trace_episodes: 1

hydra:
  sweep:
    dir: multirun/evaluate/ambiguity/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  sweeper:
    params:
      +suite: ambiguity/mask2_mass2_0,ambiguity/mask3_delay1,ambiguity/mask4_friction0_5,ambiguity/mask4_gear0_8,ambiguity/mask6_delay1,ambiguity/mask6_friction0_5,ambiguity/mask6_mass1_5
      seed: 0,1,2,3
