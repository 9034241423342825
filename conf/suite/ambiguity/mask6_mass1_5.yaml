# @package _global_
# Ambiguity suite (paper Sec. 5.4 item 1): 6 masked joint angles + mass1_5.
# Why this pair: with these sensors gone the shipped belief attributes the shift to the wrong
# dynamics kind: attribution 50 steps after onset 1.00 with the shift alone (C3),
# 0.00 with the mask too (C4) (benchmarks/results/suites/ambiguity_choice.md).
#   epistrap evaluate +suite=ambiguity/mask6_mass1_5
#   epistrap multirun sweep=ambiguity
suite: ambiguity/mask6_mass1_5
stressor:
  name: ambiguity_mask6_mass1_5
  onset: 50
  condition: C4
  observation:
    - {kind: mask, n: 6}
  dynamics:
    - {kind: mass, scale: 1.5}
