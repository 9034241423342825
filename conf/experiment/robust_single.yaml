# @package _global_
# Reference agent `robust_single` (README "Reference agents"): LSTM-PPO on Walker2d-v5 under
# `randomize=grid_single` (each episode nominal, observation half only or dynamics half only),
# with its previous action as input, CAPS's temporal smoothness term, a fall penalty and a
# longer horizon (gamma 0.995), 4M frames from scratch; the shipped checkpoint is the one
# benchmarks/select_checkpoint.py picked on validation seeds (3.4M frames).
defaults:
  - walker2d_base
  - /randomize: grid_single
  - _self_
experiment:
  name: robust_single
agent:
  total_frames: 4000000
  prev_action: true
  smooth_coeff: 1.0
  fall_penalty: 200.0
  gamma: 0.995
