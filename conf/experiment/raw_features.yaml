# @package _global_
# A mixin: the belief's feature columns left out of the running observation normaliser
# (agent.norm_features=false). Used by belief_rma_teacher_raw and its phase 2, belief_rma_raw.
agent:
  norm_features: false
