# @package _global_
# The belief-conditioned agent, sixth design (#21), phase 2: the from-scratch teacher with raw
# feature columns (experiment=belief_rma_teacher_raw, which read the true θ) fine-tuned onto the
# frozen belief's features in the same columns, agent.norm_features=false as the teacher (a
# resume that changes it is refused), 1M frames more; checkpoints kept for `epistrap ship`.
#   epistrap train experiment=belief_rma_raw resume=RUN_OF_THE_TEACHER/checkpoint.pt
defaults:
  - /randomize: grid_single
  - override /env: walker2d
  - override /agent: lstm_ppo
experiment:
  name: belief_rma_raw
resume: TEACHER_RUN/checkpoint.pt  # replace: the belief_rma_teacher_raw run this continues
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
  norm_features: false
  smooth_coeff: 1.0
  fall_penalty: 200.0
  gamma: 0.995
seed: 0
