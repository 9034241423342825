# The low-gear gait formed together with blind and late walking (#36, design 6i): a policy that
# first learnt gear x0.6 alone does not learn masks or 2-3-step delays when widened (6f; cloning
# paper_hard's actions there breaks its gait, 6g), and paper_hard's policy, which walks masked
# and late, does not learn low gear even when every episode drops it (6h: 0.3 % of 5,270 gear
# episodes lasted 1,000 steps in 1.4M frames; from scratch the gear specialist had 72 % within
# 1M). So the gait is formed from scratch with the gear drop in 3 of 4 episodes (gear x[0.5,
# 0.8], the rest a 1-3-step delay) and a mask of 1-6 angles in half of them, each half on
# independently; onset in [0, 300], from step 0 in 30 %.
defaults: [schema, _self_]
name: gear_sensing
mode: joint
p_observation: 0.5
p_dynamics: 1.0
onset: [0, 300]
p_onset_zero: 0.3
observation:
  - {kind: mask, ranges: {n: [1.0, 6.0]}, weight: 1.0}
dynamics:
  - {kind: gear, ranges: {scale: [0.5, 0.8]}, weight: 3.0}
  - {kind: action_delay, ranges: {steps: [1.0, 3.0]}, weight: 1.0}
