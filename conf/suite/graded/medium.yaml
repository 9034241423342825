# @package _global_
# Graded suite, level medium: more noise and dropping (RWRL medium: drop 0.05), a 1-step
# action delay (RWRL adds delays from its easy level on) and a heavier torso reached by a
# 100-step ramp (RWRL's perturbations are non-stationary; our `ramp` schedule).
#   epistrap evaluate +suite=graded/medium
suite: graded/medium
stressor:
  name: graded_medium
  onset: 50
  condition: C4
  observation:
    - {kind: noise, std: 0.1}
    - {kind: drop, prob: 0.05}
  dynamics:
    - {kind: action_delay, steps: 1}
    - {kind: mass, scale: 1.5, schedule: {kind: ramp, ramp_steps: 100}}
