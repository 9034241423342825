# @package _global_
# The first `robust_joint` recipe (shipped until 2026-12-15; README "Reference agents"):
# LSTM-PPO on Walker2d-v5 under `randomize=joint` (each half on
# independently with p 1/2, so both co-occur in 1/4 of the episodes), 3M frames, async collector.
defaults:
  - walker2d_base   # 16 x 128, as the shipped agent was trained (the defaults are now 32 x 64)
  - /randomize: joint
  - _self_
experiment:
  name: robust_joint_v1
agent:
  total_frames: 3000000
