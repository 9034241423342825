# Feed-forward PPO (CleanRL-style MLP actor and critic); same loss and data path as lstm_ppo.
defaults: [schema, _self_]
name: mlp_ppo
recurrent: false
mlp_hidden: [64, 64]
total_frames: 1000000
num_envs: 16
rollout_len: 128
epochs: 10
num_minibatches: 32
lr: 3.0e-4
checkpoint_interval: 100000
