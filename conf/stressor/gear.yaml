# Dynamics half only: every actuator's gear x0.6 (a weakened joint / "loose wheel").
defaults: [schema, _self_]
name: gear
onset: 50
observation: []
dynamics:
  - {kind: gear, scale: 0.6}
condition: C3
