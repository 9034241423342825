# The shipped Walker2d belief (epistrap/assets/walker2d_belief/, docs/belief.md) and the recipe
# that trained it: `epistrap train-belief ship=true` (belief=walker2d is train-belief's default).
# Other commands load it with belief=walker2d (belief.checkpoint names it).
defaults: [schema, _self_]
name: walker2d
checkpoint: walker2d
# p(theta) (paper Sec. 5.3): the `joint` randomize preset (each half on independently) widened
# to every mask of the paper grid (1-6 joint angles) and shifted off the values that are
# nominal (a 0-step delay, a 0-dim mask, noise below 0.02 are no perturbation to identify);
# onset in [0, 200] instead of [0, 300]: many episodes end in a fall, so an earlier onset gives
# more shifted rows to learn from.
prior:
  name: belief_walker2d
  mode: joint
  p_observation: 0.5
  p_dynamics: 0.6
  onset: [0, 200]
  observation:
    - {kind: mask, ranges: {n: [1.0, 6.0]}, weight: 2.0}
    - {kind: noise, ranges: {std: [0.02, 0.1]}, weight: 1.0}
  dynamics:
    - {kind: action_delay, ranges: {steps: [1.0, 3.0]}}
    - {kind: mass, ranges: {scale: [0.5, 2.0]}}
    - {kind: friction, ranges: {scale: [0.3, 1.5]}}
    - {kind: gear, ranges: {scale: [0.5, 1.0]}}
