# `single` concentrated on the paper grid's stressors (untested recipe, see README "Reference
# agents"): P(PO only) = P(dynamics only) = 0.4, masks of 1-3 angles 3x as likely as noise,
# delays of 1-3 steps 3x as likely as each other dynamics kind; mass only heavier.
defaults: [schema, _self_]
name: grid_single
mode: single
p_observation: 0.4
p_dynamics: 0.4
onset: [0, 300]
observation:
  - {kind: mask, ranges: {n: [1.0, 3.0]}, weight: 3.0}
  - {kind: noise, ranges: {std: [0.0, 0.1]}, weight: 1.0}
dynamics:
  - {kind: action_delay, ranges: {steps: [1.0, 3.0]}, weight: 3.0}
  - {kind: mass, ranges: {scale: [1.0, 2.0]}, weight: 1.0}
  - {kind: friction, ranges: {scale: [0.3, 1.5]}, weight: 1.0}
  - {kind: gear, ranges: {scale: [0.5, 1.0]}, weight: 1.0}
