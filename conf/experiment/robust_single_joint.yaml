# @package _global_
# Control of experiment=belief_rma_joint without the belief: the shipped robust_single (3.4M
# frames) fine-tuned 1M frames more under randomize=grid_joint (both halves at once in 36 % of
# episodes), same recipe (#21).
#   epistrap train experiment=robust_single_joint
defaults:
  - robust_single
  - override /randomize: grid_joint
  - _self_
experiment:
  name: robust_single_joint
resume: robust_single
agent:
  total_frames: 4400000
  keep_checkpoints: true
