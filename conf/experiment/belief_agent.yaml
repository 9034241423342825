# @package _global_
# The belief-conditioned agent `belief_agent` (#21; RMA's recipe): robust_single's recipe
# (randomize=grid_single, previous action as input, smoothness term, fall penalty, gamma 0.995,
# 4M frames from scratch) with the frozen shipped belief's posterior summary appended to the
# observation (agent.belief_input=walker2d; epistrap/belief/conditioning.py). Only the input
# differs from robust_single, so the two measure what reading the belief buys.
#   epistrap train experiment=belief_agent
defaults:
  - /randomize: grid_single
  - override /env: walker2d
  - override /agent: lstm_ppo
experiment:
  name: belief_agent
agent:
  total_frames: 4000000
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
