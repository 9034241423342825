# Feed-forward PPO (CleanRL-style MLP actor and critic); same loss and data path as lstm_ppo.
# Fields not set here are AgentConfig's defaults (epistrap/config/agent.py).
defaults: [schema, _self_]
name: mlp_ppo
recurrent: false
num_envs: 16
rollout_len: 128
num_minibatches: 32
lr: 3.0e-4   # CleanRL's
