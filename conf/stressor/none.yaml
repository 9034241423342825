# No perturbation: all four conditions equal C1 (a control for sweeps).
defaults: [schema, _self_]
name: none
onset: 50
observation: []
dynamics: []
