# Domain randomisation with co-occurring halves: each half is on independently with
# probability 1/2 (so 1/4 of episodes are nominal and 1/4 carry both halves), same kinds,
# ranges and onset as `single`.
defaults: [schema, _self_]
name: joint
mode: joint
p_observation: 0.5
p_dynamics: 0.5
onset: [0, 300]
observation:
  - {kind: mask, ranges: {n: [0.0, 3.0]}}
  - {kind: noise, ranges: {std: [0.0, 0.1]}}
dynamics:
  - {kind: action_delay, ranges: {steps: [0.0, 3.0]}}
  - {kind: mass, ranges: {scale: [0.5, 2.0]}}
  - {kind: friction, ranges: {scale: [0.3, 1.5]}}
  - {kind: gear, ranges: {scale: [0.5, 1.0]}}
