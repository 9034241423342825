# @package _global_
# The belief-conditioned agent, fifth design (#21), phase 2 after the from-scratch teacher
# (experiment=belief_rma_teacher_scratch, which read the true θ) fine-tuned onto the frozen belief's
# features in the same columns (no widening: the input is the same size), 1M frames more;
# checkpoints kept for `epistrap ship ... --select`.
#   epistrap train experiment=belief_rma_scratch resume=RUN_OF_THE_TEACHER/checkpoint.pt
defaults:
  - /randomize: grid_single
  - override /env: walker2d
  - override /agent: lstm_ppo
experiment:
  name: belief_rma_scratch
resume: TEACHER_RUN/checkpoint.pt  # replace: the belief_rma_teacher_scratch run this continues
agent:
  total_frames: 5000000
  num_envs: 16
  rollout_len: 128
  collector: async
  checkpoint_interval: 100000
  keep_checkpoints: true
  prev_action: true
  belief_input: walker2d
  belief_teacher: false
  smooth_coeff: 1.0
  fall_penalty: 200.0
  gamma: 0.995
seed: 0
