# No kappa estimator during training.
defaults: [schema, _self_]
name: none
