# Dynamics half only: sliding friction of every geom x0.5 (MuJoCo uses the max of a pair).
defaults: [schema, _self_]
name: friction
onset: 50
observation: []
dynamics:
  - {kind: friction, scale: 0.5}
condition: C3
