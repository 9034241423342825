# The paper's representative configuration: 1 masked joint angle (of 17 dims) + 1-step action
# delay from t = 50. Train applies C4 (both halves); evaluate runs C1-C4 of it.
defaults: [schema, _self_]
name: combined
onset: 50
observation:
  - {kind: mask, n: 1}
dynamics:
  - {kind: action_delay, steps: 1}
condition: C4
