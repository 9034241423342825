# @package _global_
# The belief-conditioned agent, second design (#21): the shipped `robust_single` (3.4M frames)
# fine-tuned with the belief's features appended to its input, their weights starting at zero
# (agent.widen_inputs: epistrap/policy/widen.py), so training starts from robust_single's walk and
# learns how much to read the belief; the same randomisation and loss as robust_single, 2M
# frames more. `belief_agent` (the first design) trained the same input from scratch and
# plateaued at half robust_single's training return (docs/belief_agent.md).
#   epistrap train experiment=belief_finetune
defaults:
  - belief_agent
  - widen_robust_single
  - _self_
experiment:
  name: belief_finetune
agent:
  total_frames: 5400000
