# @package _global_
# The first `robust_single` recipe (shipped until 2026-12-15; README "Reference agents"):
# LSTM-PPO on Walker2d-v5 under `randomize=single` (each
# episode nominal, observation half only or dynamics half only), 3M frames, async collector.
defaults:
  - walker2d_base   # 16 x 128, as the shipped agent was trained (the defaults are now 32 x 64)
  - /randomize: single
  - _self_
experiment:
  name: robust_single_v1
agent:
  total_frames: 3000000
