# @package _global_
# The belief agent of RMA's two phases (checkpoint=belief_rma, 5.9M frames) fine-tuned 1M frames
# more under randomize=grid_joint, whose draws include both halves at once (36 % of episodes),
# so the belief-reading policy also trains on C4's kind of episode (#21). Its control without
# the belief: experiment=robust_single_joint (the same draws and frames from robust_single).
#   epistrap train experiment=belief_rma_joint
defaults:
  - belief_agent
  - override /randomize: grid_joint
  - _self_
experiment:
  name: belief_rma_joint
resume: belief_rma
agent:
  total_frames: 6900000
