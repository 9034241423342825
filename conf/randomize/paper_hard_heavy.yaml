# `paper_hard` with the dynamics halves that every design fell in drawn far more often (#36,
# design 5): fine-tuned from paper_hard's 12M checkpoint, neither the exact θ as input (4a) nor
# half the stressors on from step 0 (4b) made one training episode with gear <= 0.7 last; a
# policy trained on gear x0.6 alone walks there (3,326). Under paper_hard a gear draw is 10 % of
# episodes (gear <= 0.7: 7 %), and those end within ~150 steps, so about 1 % of the frames.
# Here P(dynamics) 0.5 (observation 0.3, nominal 0.2), gear weight 6 and mass 3 of 13: a gear
# draw is 23 % of episodes (gear <= 0.7: 15 %), mass 12 %, a 3-step delay 6 %.
defaults: [paper_hard, _self_]
name: paper_hard_heavy
p_observation: 0.3
p_dynamics: 0.5
dynamics:
  - {kind: action_delay, ranges: {steps: [1.0, 2.0]}, weight: 2.0}
  - {kind: action_delay, ranges: {steps: [3.0, 3.0]}, weight: 1.5}
  - {kind: mass, ranges: {scale: [1.4, 2.2]}, weight: 3.0}
  - {kind: friction, ranges: {scale: [0.3, 1.5]}, weight: 0.5}
  - {kind: gear, ranges: {scale: [0.5, 0.8]}, weight: 6.0}
