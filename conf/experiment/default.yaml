# No preset: the groups' defaults.
defaults: [schema, _self_]
name: default
