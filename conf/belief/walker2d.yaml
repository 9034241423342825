# The shipped Walker2d belief (epistrap/assets/walker2d_belief/, docs/belief.md) and the recipe
# that trained it: `epistrap train-belief ship=true` (belief=walker2d is train-belief's default).
# Other commands load it with belief=walker2d (belief.checkpoint names it).
defaults: [schema, _self_]
name: walker2d
checkpoint: walker2d
# innovation features of a frozen nominal one-step model (epistrap/belief/nominal.py) that
# knows which sensors read 0
residuals: true
nominal_width: 256
nominal_epochs: 30
nominal_masks: true
data_steps: 800000
epochs: 30
select_best: true
# p(theta) (paper Sec. 5.3): the `joint` randomize preset (each half on independently) widened
# to every mask of the paper grid (1-6 joint angles), without the shifts no sensor can tell from
# nominal (a 0-step delay, a 0-dim mask, noise below 0.02; mass within x[0.85, 1.15]; more grip
# than nominal; gear above x0.85: docs/belief.md, "alternatives"), onset in [0, 200] (many
# episodes end in a fall: an earlier onset gives more shifted rows to learn from).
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
    - {kind: mass, ranges: {scale: [0.5, 0.85]}, weight: 0.4}
    - {kind: mass, ranges: {scale: [1.15, 2.0]}, weight: 0.6}
    - {kind: friction, ranges: {scale: [0.3, 0.7]}}
    - {kind: gear, ranges: {scale: [0.5, 0.85]}}
