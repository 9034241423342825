# @package _global_
# The belief-conditioned agent, fifth design (#21), phase 2 after the from-scratch teacher
# (experiment=belief_rma_teacher_scratch, which read the true θ) fine-tuned onto the frozen belief's
# features in the same columns (no widening: the input is the same size), 1M frames more;
# checkpoints kept for `epistrap ship ... --select`.
#   epistrap train experiment=belief_rma_scratch resume=RUN_OF_THE_TEACHER/checkpoint.pt
defaults:
  - rma_student
  - _self_
experiment:
  name: belief_rma_scratch
