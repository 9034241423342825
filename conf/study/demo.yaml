# The study of issue #37's demo (benchmarks/study_demo.sh): a short recipe (8k frames of PPO)
# with three training seeds against two shipped agents on the tiny grid (4 configurations,
# 2 paired episodes of 100 steps), analysed together with seed CIs. A few minutes on two cores.
#   epistrap study demo --dir outputs/study_demo
defaults: [schema, _self_]
name: demo
recipes:
  - name: ppo8k
    overrides: [agent.total_frames=8192, agent.num_envs=8, agent.rollout_len=64,
                agent.checkpoint_interval=2048]
    seeds: [0, 1, 2]
shipped: [nominal, robust_single]
sweeps:
  - name: tiny
    overrides: [sweep=tiny, episodes=2, env.max_episode_steps=100]
n_boot: 200
