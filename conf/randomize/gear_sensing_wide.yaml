# `gear_sensing` with every other half of the paper grid in the same from-scratch prior (#36,
# design 6k): gear_sensing's gait walks gear x0.6 and the masks (6i stage 1: 2,917 / 0 %, C2 26 %
# falls) but was never shown nominal, mass or friction, and widening it afterwards under
# paper_hard lost the gear again (6i stage 2) or kept part of it at the cost of R_C1 (6j). Here
# the gait is formed under all of them at once: each half on independently (mode joint), a mask
# of 1-6 angles or sensor noise in half the episodes, a dynamics half in 4 of 5 — gear x[0.5, 0.8]
# still the commonest (3 of 6.5), a 1-3-step delay 1.5, torso mass x[1.4, 2.2] 1.5, friction 0.5 —
# so 10 % of episodes are nominal and a gear draw is 37 % of them.
defaults: [gear_sensing, _self_]
name: gear_sensing_wide
p_observation: 0.5
p_dynamics: 0.8
observation:
  - {kind: mask, ranges: {n: [1.0, 6.0]}, weight: 3.0}
  - {kind: noise, ranges: {std: [0.0, 0.1]}, weight: 1.0}
dynamics:
  - {kind: gear, ranges: {scale: [0.5, 0.8]}, weight: 3.0}
  - {kind: action_delay, ranges: {steps: [1.0, 3.0]}, weight: 1.5}
  - {kind: mass, ranges: {scale: [1.4, 2.2]}, weight: 1.5}
  - {kind: friction, ranges: {scale: [0.3, 1.5]}, weight: 0.5}
