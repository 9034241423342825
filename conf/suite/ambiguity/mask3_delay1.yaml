# @package _global_
# Ambiguity suite (paper Sec. 5.4 item 1): 3 masked joint angles + delay1.
# Why this pair: with these sensors gone the shipped belief attributes the shift to the wrong
# dynamics kind: attribution 50 steps after onset 1.00 with the shift alone (C3),
# 0.62 with the mask too (C4) (benchmarks/results/suites/ambiguity_choice.md).
#   epistrap evaluate +suite=ambiguity/mask3_delay1
#   epistrap multirun sweep=ambiguity
suite: ambiguity/mask3_delay1
stressor:
  name: ambiguity_mask3_delay1
  onset: 50
  condition: C4
  observation:
    - {kind: mask, n: 3}
  dynamics:
    - {kind: action_delay, steps: 1}
