# @package _global_
# Reference agent `robust_joint` (README "Reference agents"): the shipped `nominal` agent (3M
# frames, C1 only) fine-tuned to 6M frames under `randomize=mild_joint` (each half on
# independently with p 1/2, so both co-occur in 1/4 of the episodes); the shipped checkpoint is
# the one benchmarks/select_checkpoint.py picked on validation seeds.
defaults:
  - walker2d_base
  - /randomize: mild_joint
  - _self_
experiment:
  name: robust_joint
resume: nominal
agent:
  total_frames: 6000000
