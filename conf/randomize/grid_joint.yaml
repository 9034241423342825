# `grid_single`'s kinds, ranges and weights with co-occurring halves: each half on independently
# with probability 0.6, so 16 % of episodes are nominal, 24 % carry only the observation half,
# 24 % only the dynamics half and 36 % both (the paper grid's C4 kind of episode). Used by
# experiment=belief_rma_joint (#21).
defaults: [schema, _self_]
name: grid_joint
mode: joint
p_observation: 0.6
p_dynamics: 0.6
onset: [0, 300]
observation:
  - {kind: mask, ranges: {n: [1.0, 3.0]}, weight: 3.0}
  - {kind: noise, ranges: {std: [0.0, 0.1]}, weight: 1.0}
dynamics:
  - {kind: action_delay, ranges: {steps: [1.0, 3.0]}, weight: 3.0}
  - {kind: mass, ranges: {scale: [1.0, 2.0]}, weight: 1.0}
  - {kind: friction, ranges: {scale: [0.3, 1.5]}, weight: 1.0}
  - {kind: gear, ranges: {scale: [0.5, 1.0]}, weight: 1.0}
