# @package _global_
# The foundation benchmark: LSTM-PPO on Walker2d-v5 C1 for 1M frames (benchmarks/learning_curve.py).
defaults:
  - override /env: walker2d
  - override /agent: lstm_ppo
experiment:
  name: learning_curve
agent:
  total_frames: 1000000
  collector: async
  checkpoint_interval: 50000
seed: 1
