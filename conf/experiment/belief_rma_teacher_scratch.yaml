# @package _global_
# The belief-conditioned agent, fifth design (#21): RMA's phase 1 as Kumar et al. (2021) run it,
# from scratch: LSTM-PPO that reads the *true* θ of each step (agent.belief_teacher, in the
# belief's feature format: epistrap/belief/teacher.py) from its first frame, under the same
# randomisation, loss options and 4M frames as `robust_single`. The third design
# (experiment=belief_rma_teacher) instead widened the shipped robust_single, whose weights
# had already learnt to walk without θ. Training-only (its checkpoint reads the privileged θ);
# phase 2 is experiment=belief_rma_scratch.
#   epistrap train experiment=belief_rma_teacher_scratch
defaults:
  - robust_single
  - _self_
experiment:
  name: belief_rma_teacher_scratch
agent:
  belief_input: walker2d
  belief_teacher: true
