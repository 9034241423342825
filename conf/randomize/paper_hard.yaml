# `paper_single` with the paper grid's hard dynamics halves drawn where they are hard (#36): the
# paper_single runs fell in 97-100 % of the grid's mass x2.0 and gear x0.6 episodes although the
# prior covered them, because uniform draws over mass [1, 2] and gear [0.5, 1] land near those
# values rarely. Mass [1.4, 2.2] and gear [0.5, 0.8]; a 3-step delay as likely as 1 or 2 (each
# its own entry); masks 1-6 as in paper_single. P(nominal) 0.2 as in grid_single.
defaults: [paper_single, _self_]
name: paper_hard
dynamics:
  - {kind: action_delay, ranges: {steps: [1.0, 2.0]}, weight: 2.0}
  - {kind: action_delay, ranges: {steps: [3.0, 3.0]}, weight: 1.5}
  - {kind: mass, ranges: {scale: [1.4, 2.2]}, weight: 2.0}
  - {kind: friction, ranges: {scale: [0.3, 1.5]}, weight: 0.5}
  - {kind: gear, ranges: {scale: [0.5, 0.8]}, weight: 2.0}
