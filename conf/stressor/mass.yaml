# Dynamics half only: torso mass (and inertia) x1.5.
defaults: [schema, _self_]
name: mass
onset: 50
observation: []
dynamics:
  - {kind: mass, scale: 1.5}
condition: C3
