# @package _global_
# Control of experiment=belief_rma_joint without the belief: the shipped robust_single (3.4M
# frames) fine-tuned 1M frames more under randomize=grid_joint (both halves at once in 36 % of
# episodes), same recipe (#21).
#   epistrap train experiment=robust_single_joint
defaults:
  - /randomize: grid_joint
  - override /env: walker2d
  - override /agent: lstm_ppo
experiment:
  name: robust_single_joint
resume: robust_single
agent:
  total_frames: 4400000
  num_envs: 16
  rollout_len: 128
  collector: async
  checkpoint_interval: 100000
  keep_checkpoints: true
  prev_action: true
  smooth_coeff: 1.0
  fall_penalty: 200.0
  gamma: 0.995
seed: 0
