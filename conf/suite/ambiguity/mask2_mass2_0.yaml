# @package _global_
# Ambiguity suite (paper Sec. 5.4 item 1): 2 masked joint angles + mass2_0.
# Why this pair: with these sensors gone the shipped belief attributes the shift to the wrong
# dynamics kind: attribution 50 steps after onset 0.75 with the shift alone (C3),
# 0.38 with the mask too (C4) (benchmarks/results/suites/ambiguity_choice.md).
#   epistrap evaluate +suite=ambiguity/mask2_mass2_0
#   epistrap multirun sweep=ambiguity
suite: ambiguity/mask2_mass2_0
stressor:
  name: ambiguity_mask2_mass2_0
  onset: 50
  condition: C4
  observation:
    - {kind: mask, n: 2}
  dynamics:
    - {kind: mass, scale: 2.0}
