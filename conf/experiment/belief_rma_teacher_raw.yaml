# @package _global_
# The belief-conditioned agent, sixth design (#21): the fifth (experiment=belief_rma_teacher_scratch,
# RMA phase 1 from scratch) with the feature columns left out of the running observation
# normaliser (agent.norm_features=false: rare one-hot columns got tiny stds there). The fifth:
# RMA phase 1 as Kumar et al. (2021) run it,
# from scratch: LSTM-PPO that reads the *true* θ of each step (agent.belief_teacher, in the
# belief's feature format: epistrap/belief/teacher.py) from its first frame, under the same
# randomisation, loss options and 4M frames as `robust_single`. The third design
# (experiment=belief_rma_teacher) instead widened the shipped robust_single, whose weights
# had already learnt to walk without θ. Training-only (its checkpoint reads the privileged θ);
# phase 2 is experiment=belief_rma_scratch.
#   epistrap train experiment=belief_rma_teacher_raw
defaults:
  - belief_rma_teacher_scratch
  - raw_features
  - _self_
experiment:
  name: belief_rma_teacher_raw
