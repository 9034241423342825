# @package _global_
# What every robust / adaptive / belief Walker2d preset shares (each lists only its differences):
# the nominal recipe (experiment=learning_curve: LSTM-PPO on Walker2d-v5, async collector) with
# 16 envs x 128 steps, a checkpoint every 100k frames, seed 0. Not a recipe of its own: every
# preset on it names itself and sets its frames.
defaults:
  - learning_curve
  - _self_
agent:
  num_envs: 16
  rollout_len: 128
  checkpoint_interval: 100000
seed: 0
