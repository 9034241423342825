# @package _global_
# Ambiguity suite (paper Sec. 5.4 item 1): 4 masked joint angles + gear0_8.
# Why this pair: with these sensors gone the shipped belief attributes the shift to the wrong
# dynamics kind: attribution 50 steps after onset 1.00 with the shift alone (C3),
# 0.31 with the mask too (C4) (benchmarks/results/suites/ambiguity_choice.md).
#   epistrap evaluate +suite=ambiguity/mask4_gear0_8
#   epistrap multirun sweep=ambiguity
suite: ambiguity/mask4_gear0_8
stressor:
  name: ambiguity_mask4_gear0_8
  onset: 50
  condition: C4
  observation:
    - {kind: mask, n: 4}
  dynamics:
    - {kind: gear, scale: 0.8}
