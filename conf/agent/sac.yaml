# SAC (TorchRL SACLoss, twin Q, automatic entropy) over a history window of the last
# agent.sac.history agent inputs: the off-policy learner beside LSTM-PPO (epistrap/rl/sac.py).
# Fields not set here are AgentConfig's / SACConfig's defaults (epistrap/config/agent.py): SB3 /
# RL Zoo's SAC for MuJoCo (256x256, batch 256, lr 3e-4, tau 0.005, 10k random frames, UTD 1).
defaults: [schema, _self_]
name: sac
trainer: sac
recurrent: false
num_envs: 4
rollout_len: 250      # a log row every 1,000 frames
lr: 3.0e-4
anneal_lr: false
normalize_obs: false  # the replay buffer holds raw windows (SB3's SAC default)
scale_rewards: false
checkpoint_interval: 50000
