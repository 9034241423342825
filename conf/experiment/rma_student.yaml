# @package _global_
# What the RMA phase-2 presets share (belief_rma, belief_rma_scratch, belief_rma_raw): the
# belief agent's input and options, resumed from its phase-1 teacher's run for 1M frames more.
# Not a recipe of its own.
defaults:
  - belief_agent
  - _self_
resume: TEACHER_RUN/checkpoint.pt  # replace: the phase-1 teacher run this continues
agent:
  total_frames: 5000000
