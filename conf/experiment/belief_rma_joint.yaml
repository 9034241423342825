# @package _global_
# The belief agent of RMA's two phases (checkpoint=belief_rma, 5.9M frames) fine-tuned 1M frames
# more under randomize=grid_joint, whose draws include both halves at once (36 % of episodes),
# so the belief-reading policy also trains on C4's kind of episode (#21). Its control without
# the belief: experiment=robust_single_joint (the same draws and frames from robust_single).
#   epistrap train experiment=belief_rma_joint
defaults:
  - /randomize: grid_joint
  - override /env: walker2d
  - override /agent: lstm_ppo
experiment:
  name: belief_rma_joint
resume: belief_rma
agent:
  total_frames: 6900000
  num_envs: 16
  rollout_len: 128
  collector: async
  checkpoint_interval: 100000
  keep_checkpoints: true
  prev_action: true
  belief_input: walker2d
  smooth_coeff: 1.0
  fall_penalty: 200.0
  gamma: 0.995
seed: 0
