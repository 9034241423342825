# A gear x0.6 specialist for the switch (#36, the expert of design 6d): every episode's actuators
# drop to gear x[0.55, 0.65] at an onset uniform in [0, 300], nothing else. The gear06_cap
# specialist (gear x0.6 from step 0) could not take over from a walking policy once the gear
# dropped mid-gait (benchmarks/learners/handover.py: falls 25 % at onset 50, 75 % at 200).
defaults: [schema, _self_]
name: gear_switch
mode: single
p_observation: 0.0
p_dynamics: 1.0
onset: [0, 300]
dynamics:
  - {kind: gear, ranges: {scale: [0.55, 0.65]}, weight: 1.0}
