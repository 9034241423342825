# @package _global_
# The belief-conditioned agent `belief_agent` (#21; RMA's recipe): robust_single's recipe
# (randomize=grid_single, previous action as input, smoothness term, fall penalty, gamma 0.995,
# 4M frames from scratch) with the frozen shipped belief's posterior summary appended to the
# observation (agent.belief_input=walker2d; epistrap/belief/conditioning.py). Only the input
# differs from robust_single, so the two measure what reading the belief buys.
#   epistrap train experiment=belief_agent
defaults:
  - robust_single
  - _self_
experiment:
  name: belief_agent
agent:
  keep_checkpoints: true
  belief_input: walker2d
