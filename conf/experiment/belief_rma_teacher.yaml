# @package _global_
# The belief-conditioned agent, third design (#21), phase 1 of RMA's recipe (Kumar et al. 2021):
# the shipped `robust_single` (3.4M frames) fine-tuned with the *true* θ appended to its input, in
# the belief's feature format (agent.belief_teacher: epistrap/belief/teacher.py), their weights
# starting at zero (agent.widen_inputs); same randomisation and loss, 1.5M frames more.
# Training-only: its checkpoint reads the privileged θ, so it is not evaluated; phase 2
# (experiment=belief_rma) fine-tunes it onto the belief's estimate of the same numbers.
#   epistrap train experiment=belief_rma_teacher
defaults:
  - belief_rma_teacher_scratch
  - widen_robust_single
  - _self_
experiment:
  name: belief_rma_teacher
agent:
  total_frames: 4900000
