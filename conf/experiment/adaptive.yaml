# @package _global_
# Reference agent `adaptive`: MaxInfo-PPO (agent=maxinfo_ppo, regime=adaptive) on Walker2d-v5 under
# the same stressor distribution and budget as the passive LSTM baseline it is compared with
# (randomize=single, 3M frames, 32 envs x 64 steps, seed 0: benchmarks/results/memories/lstm_robust_single).
# Without the warm-up (OmniSafe's behaviour) the agent learned to stand: benchmarks/results/adaptive/no_warmup.
defaults:
  - robust_single_v1
  - override /agent: maxinfo_ppo
  - override /regime: adaptive
  - _self_
experiment:
  name: adaptive
agent:
  maxinfo:
    constraint_warmup_frames: 500000   # lambda held at lambda_init for the first 0.5M frames (README)
  num_envs: 32
  rollout_len: 64
