# @package _global_
# A mixin: start from the shipped robust_single, its input widened to the preset's (the new
# columns' weights at zero: agent.widen_inputs, epistrap/policy/widen.py). Used by
# belief_finetune and belief_rma_teacher.
resume: robust_single
agent:
  widen_inputs: true
