# @package _global_
# Reference agent `adaptive`: MaxInfo-PPO (agent=maxinfo_ppo, regime=adaptive) on Walker2d-v5 under
# the same stressor distribution and budget as the passive LSTM baseline it is compared with
# (randomize=single, 3M frames, 32 envs x 64 steps, seed 0: benchmarks/results/memories/lstm).
defaults:
  - /randomize: single
  - override /env: walker2d
  - override /agent: maxinfo_ppo
  - override /regime: adaptive
experiment:
  name: adaptive
agent:
  total_frames: 3000000
  num_envs: 32
  rollout_len: 64
  collector: async
  checkpoint_interval: 100000
seed: 0
