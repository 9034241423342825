# No belief (the default wherever a belief is optional): nothing is loaded or logged.
defaults: [schema, _self_]
name: none
