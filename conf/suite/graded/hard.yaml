# @package _global_
# Graded suite, level hard: RWRL hard's drop rate 0.1 with noise 0.3 (RWRL's medium value) and
# one masked joint angle; 2-step action delay, halved friction and a torso mass that drifts
# (random walk of its level in [0.5, 2], i.e. mass x1.25..x2.0, paired across C3/C4).
#   epistrap evaluate +suite=graded/hard
suite: graded/hard
stressor:
  name: graded_hard
  onset: 50
  condition: C4
  observation:
    - {kind: noise, std: 0.3}
    - {kind: drop, prob: 0.1}
    - {kind: mask, n: 1}
  dynamics:
    - {kind: action_delay, steps: 2}
    - {kind: friction, scale: 0.5}
    - {kind: mass, scale: 1.5, schedule: {kind: drift, drift_std: 0.05, drift_bounds: [0.5, 2.0]}}
