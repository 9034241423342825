# @package _global_
# What every Walker2d training preset shares (each preset below lists only its differences):
# LSTM-PPO on Walker2d-v5, 16 envs x 128 steps with the async collector, a checkpoint every
# 100k frames, seed 0. Not a recipe of its own.
defaults:
  - override /env: walker2d
  - override /agent: lstm_ppo
agent:
  num_envs: 16
  rollout_len: 128
  collector: async
  checkpoint_interval: 100000
seed: 0
