# `grid_single` widened to the whole paper grid (#36): the grid masks 4 and 6 angles too, and its
# hard dynamics halves (gear x0.6, torso mass x2.0) broke every agent trained on grid_single,
# which draws gear, mass and friction in ~7 % of episodes each. Masks of 1-6 angles; gear and
# mass twice as likely, friction (not on the grid) half as likely; the rest as grid_single.
defaults: [grid_single, _self_]
name: paper_single
observation:
  - {kind: mask, ranges: {n: [1.0, 6.0]}, weight: 3.0}
  - {kind: noise, ranges: {std: [0.0, 0.1]}, weight: 1.0}
dynamics:
  - {kind: action_delay, ranges: {steps: [1.0, 3.0]}, weight: 3.0}
  - {kind: mass, ranges: {scale: [1.0, 2.0]}, weight: 2.0}
  - {kind: friction, ranges: {scale: [0.3, 1.5]}, weight: 0.5}
  - {kind: gear, ranges: {scale: [0.5, 1.0]}, weight: 2.0}
