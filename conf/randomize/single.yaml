# Domain randomisation, one half at a time: each training episode is nominal (1/3), has an
# observation stressor only (1/3) or a dynamics stressor only (1/3), never both, from a uniform
# onset in [0, 300]. Ranges cover the paper's evaluation grid (1-3 step delays, mass x1.5/x2,
# gear x0.6, 1-3 masked joint angles) so robustness to each stressor alone can be learned.
defaults: [schema, _self_]
name: single
mode: single
p_observation: 0.3333
p_dynamics: 0.3333
onset: [0, 300]
observation:
  - {kind: mask, ranges: {n: [0.0, 3.0]}}
  - {kind: noise, ranges: {std: [0.0, 0.1]}}
dynamics:
  - {kind: action_delay, ranges: {steps: [0.0, 3.0]}}
  - {kind: mass, ranges: {scale: [0.5, 2.0]}}
  - {kind: friction, ranges: {scale: [0.3, 1.5]}}
  - {kind: gear, ranges: {scale: [0.5, 1.0]}}
