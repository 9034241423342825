# @package _global_
# The belief-conditioned agent, sixth design (#21), phase 2: the from-scratch teacher with raw
# feature columns (experiment=belief_rma_teacher_raw, which read the true θ) fine-tuned onto the
# frozen belief's features in the same columns, agent.norm_features=false as the teacher (a
# resume that changes it is refused), 1M frames more; checkpoints kept for `epistrap ship`.
#   epistrap train experiment=belief_rma_raw resume=RUN_OF_THE_TEACHER/checkpoint.pt
defaults:
  - rma_student
  - raw_features
  - _self_
experiment:
  name: belief_rma_raw
