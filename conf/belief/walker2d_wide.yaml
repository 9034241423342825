# The first recipe (docs/belief.md, "alternatives"): the raw features only, on the wide prior
# (the `joint` preset's ranges: mass x[0.5, 2], friction x[0.3, 1.5], gear x[0.5, 1]).
#   epistrap train-belief belief=walker2d_wide                        # "plain"
#   epistrap train-belief belief=walker2d_wide belief.residuals=true belief.epochs=30
defaults: [walker2d, _self_]
name: walker2d_wide
checkpoint: null
residuals: false
nominal_width: 128
nominal_epochs: 8
nominal_masks: false
data_steps: 400000
epochs: 20
select_best: false
prior:
  name: belief_walker2d
  dynamics:
    - {kind: action_delay, ranges: {steps: [1.0, 3.0]}}
    - {kind: mass, ranges: {scale: [0.5, 2.0]}}
    - {kind: friction, ranges: {scale: [0.3, 1.5]}}
    - {kind: gear, ranges: {scale: [0.5, 1.0]}}
