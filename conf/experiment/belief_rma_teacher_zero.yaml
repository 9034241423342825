# @package _global_
# The belief-conditioned agent, seventh design (#21): the sixth (experiment=belief_rma_teacher_raw:
# RMA phase 1 from scratch, the true θ's features unnormalised) with the weights that read the
# feature columns zero at the start (agent.zero_features), so the fresh policy first learns as
# robust_single does, without them, and PPO grows those weights as they pay. Why: every run
# from scratch with the 32 feature columns (belief_agent, the fifth and the sixth designs) learnt
# at about half robust_single's rate over its first 0.5M frames (docs/belief_agent.md).
# Training-only, like every teacher; its phase 2 would be experiment=belief_rma_raw with
# resume= this run's checkpoint.
#   epistrap train experiment=belief_rma_teacher_zero
defaults:
  - belief_rma_teacher_raw
  - _self_
experiment:
  name: belief_rma_teacher_zero
agent:
  zero_features: true
