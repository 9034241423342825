# @package _global_
# #36 design 6: robust_single's recipe under randomize=paper_hard with a gear x0.6 specialist's
# greedy actions as a behaviour-cloning target on every gear-shifted step (gear <= 0.75 of
# nominal in force), beside the PPO loss (agent.trainer=ppo_distil, epistrap/rl/distil.py). Why:
# every randomised PPO recipe fell in all of the grid's gear x0.6 episodes while a policy trained
# on that half alone walks there. The expert is any PPO checkpoint on the same inputs, e.g.
#   epistrap train +stressor=gear stressor.onset=0 agent.collector=lean agent.num_envs=32 \
#     agent.rollout_len=128 agent.total_frames=3000000 agent.prev_action=true \
#     agent.fall_penalty=200 agent.gamma=0.995 agent.smooth_coeff=1.0 hydra.run.dir=runs/gear06
#   epistrap train experiment=distil_gear agent.distil.expert=runs/gear06/checkpoint.pt \
#     resume=benchmarks/results/issue36/paper_hard/checkpoint.pt agent.total_frames=15000000
defaults:
  - robust_single
  - override /randomize: paper_hard
  - _self_
experiment:
  name: distil_gear
agent:
  trainer: ppo_distil
  collector: lean  # the gear signal reaches the trainer through the lean collector
