# Observation half only: independent Gaussian noise on every observation dim.
defaults: [schema, _self_]
name: noise
onset: 50
observation:
  - {kind: noise, std: 0.1}
dynamics: []
condition: C2
