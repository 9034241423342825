# @package _global_
# Graded suite, level easy (RWRL's combined-challenge idea, measured by the paired design):
# observation half = Gaussian noise + dropped sensors, dynamics half = a heavier torso,
# all from t = 50. C1-C4 of it give L2 (sensors), L3 (dynamics), L4 (both) and S per level.
# Kinds as RWRL's easy level (noise 0.1, dropped obs 0.01, a physical perturbation), magnitudes
# ours: RWRL's values are for dm_control's 25 ms steps and raw observations (README, Suites).
#   epistrap evaluate +suite=graded/easy          one level
#   epistrap multirun sweep=graded                 all three levels x 4 seeds
suite: graded/easy
stressor:
  name: graded_easy
  onset: 50
  condition: C4
  observation:
    - {kind: noise, std: 0.05}
    - {kind: drop, prob: 0.01}
  dynamics:
    - {kind: mass, scale: 1.2}
