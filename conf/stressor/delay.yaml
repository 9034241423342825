# Dynamics half only: 1-step action delay (paper C3).
defaults: [schema, _self_]
name: delay
onset: 50
observation: []
dynamics:
  - {kind: action_delay, steps: 1}
condition: C3
