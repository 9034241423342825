# #36: design 6f as a family — three training seeds of the staged recipe, each stage a recipe
# continuing the previous one's run of the same seed (recipes[].after), then the paper grid.
#   spec:   gear x0.6 from step 0 alone, 3M frames (the gear x0.6 specialist, gear06_cap)
#   switch: the drop at an onset in [0, 300] (randomize=gear_switch), to 5M (gear_switch.sh)
#   widen:  PPO under randomize=paper_hard with the switch stage's own actions as the cloning
#           target on gear-shifted steps (ppo_distil, coeff 1, after 10 steps), to 17.5M
#           (switch_anchor.sh continued)
# One command; a rerun resumes every stage from its checkpoint (a seed takes ~1 h alone here):
#   epistrap study benchmarks/results/issue36/study_anchor_family.yaml
name: issue36_anchor_family
dir: /work/runs/study_anchor_family
recipes:
  - name: spec
    seeds: [0, 1, 2]
    overrides: [+stressor=gear, stressor.onset=0, agent.collector=lean, agent.num_envs=32,
                agent.rollout_len=128, agent.total_frames=3000000, agent.prev_action=true,
                agent.fall_penalty=200, agent.gamma=0.995, agent.smooth_coeff=1.0,
                agent.checkpoint_interval=500000]
  - name: switch
    after: spec
    seeds: [0, 1, 2]
    overrides: [+randomize=gear_switch, agent.collector=lean, agent.num_envs=32,
                agent.rollout_len=128, agent.total_frames=5000000, agent.prev_action=true,
                agent.fall_penalty=200, agent.gamma=0.995, agent.smooth_coeff=1.0,
                agent.checkpoint_interval=500000]
  - name: anchor
    after: switch
    seeds: [0, 1, 2]
    overrides: [experiment=distil_gear, randomize=paper_hard, agent.num_envs=32,
                "agent.distil.expert={after}", agent.distil.coeff=1.0,
                agent.distil.after_steps=10, agent.total_frames=17500000,
                agent.checkpoint_interval=500000]
sweeps:
  - name: paper
    overrides: [sweep=paper]
    agents: [anchor]
n_boot: 1000
