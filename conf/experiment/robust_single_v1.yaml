# @package _global_
# The first `robust_single` recipe (shipped until 2026-12-15; README "Reference agents"):
# LSTM-PPO on Walker2d-v5 under `randomize=single` (each
# episode nominal, observation half only or dynamics half only), 3M frames, async collector.
defaults:
  - /randomize: single
  - override /env: walker2d
  - override /agent: lstm_ppo
experiment:
  name: robust_single_v1
agent:
  total_frames: 3000000
  num_envs: 16      # as the shipped agent was trained (the defaults are now 32 x 64)
  rollout_len: 128
  collector: async
  checkpoint_interval: 100000
seed: 0
