# Observation half only: the first joint-angle dim reads 0 from onset on (paper C2).
defaults: [schema, _self_]
name: masked
onset: 50
observation:
  - {kind: mask, n: 1}
dynamics: []
condition: C2
