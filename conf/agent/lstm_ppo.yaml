# LSTM-PPO (TorchRL LSTMModule actor and critic, ClipPPOLoss, GAE shifted over the LSTM critic).
defaults: [schema, _self_]
name: lstm_ppo
recurrent: true
lstm_hidden: 64
mlp_hidden: [64, 64]
total_frames: 1000000
num_envs: 32   # x rollout_len 64 = 2048 frames per batch; 2x the envs per policy step halves its overhead
rollout_len: 64
seq_len: 16
epochs: 10
num_minibatches: 8
lr: 6.0e-4   # 2x CleanRL: our minibatches are 4x larger (256 frames), so fewer steps per batch
anneal_lr: true
gamma: 0.99
lmbda: 0.95
clip_epsilon: 0.2
entropy_coeff: 0.0
critic_coeff: 0.5
max_grad_norm: 0.5
impl: fused   # fused = ClipPPOLoss and policy numbers on the torch modules (faster); torchrl = TorchRL modules
checkpoint_interval: 100000
collector: sync   # async = overlap collection and update on 2 cores (not bit-reproducible)
