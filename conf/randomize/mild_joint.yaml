# `joint` on `mild_single`'s stressors: each half on independently with probability 1/2 (1/4 of
# episodes nominal, 1/4 with both halves), same kinds, ranges, weights and onset as mild_single.
defaults: [schema, _self_]
name: mild_joint
mode: joint
p_observation: 0.5
p_dynamics: 0.5
onset: [0, 300]
observation:
  - {kind: mask, ranges: {n: [1.0, 1.0]}, weight: 2.0}
  - {kind: noise, ranges: {std: [0.0, 0.1]}, weight: 1.0}
dynamics:
  - {kind: action_delay, ranges: {steps: [1.0, 1.0]}, weight: 2.0}
  - {kind: mass, ranges: {scale: [1.0, 1.5]}, weight: 1.0}
  - {kind: friction, ranges: {scale: [0.5, 1.5]}, weight: 1.0}
  - {kind: gear, ranges: {scale: [0.6, 1.0]}, weight: 1.0}
