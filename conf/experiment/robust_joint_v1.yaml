# @package _global_
# The first `robust_joint` recipe (shipped until 2026-12-15; README "Reference agents"):
# LSTM-PPO on Walker2d-v5 under `randomize=joint` (each half on
# independently with p 1/2, so both co-occur in 1/4 of the episodes), 3M frames, async collector.
defaults:
  - robust_single_v1  # 16 x 128 and 3M frames, as the shipped agent was trained
  - override /randomize: joint
  - _self_
experiment:
  name: robust_joint_v1
