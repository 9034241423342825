# A minute-long study: a 4k-frame PPO recipe with two training seeds beside the shipped
# nominal agent on one configuration (2 episodes, 100-step episodes). `epistrap study smoke`.
defaults: [schema, _self_]
name: smoke
recipes:
  - name: ppo4k
    overrides: [agent.total_frames=4096, agent.num_envs=8, agent.rollout_len=64]
    seeds: [0, 1]
shipped: [nominal]
sweeps:
  - name: one
    overrides: [sweep=tiny, +observation=mask1, +dynamics=delay1, episodes=2,
                env.max_episode_steps=100]
n_boot: 200
