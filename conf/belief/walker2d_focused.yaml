# The shipped recipe (walker2d) on a prior without the near-nominal shifts nothing can tell from
# nominal (docs/belief.md, "alternatives"): mass x[0.5, 0.85] or x[1.15, 2.0], friction
# x[0.3, 0.7] (more grip than nominal changes nothing a walker feels), gear x[0.5, 0.85].
#   epistrap train-belief belief=walker2d_focused
defaults: [walker2d, _self_]
name: walker2d_focused
checkpoint: null
residuals: true
epochs: 40
prior:
  name: belief_walker2d_focused
  dynamics:
    - {kind: action_delay, ranges: {steps: [1.0, 3.0]}}
    - {kind: mass, ranges: {scale: [0.5, 0.85]}, weight: 0.4}
    - {kind: mass, ranges: {scale: [1.15, 2.0]}, weight: 0.6}
    - {kind: friction, ranges: {scale: [0.3, 0.7]}}
    - {kind: gear, ranges: {scale: [0.5, 0.85]}}
