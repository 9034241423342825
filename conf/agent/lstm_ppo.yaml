# LSTM-PPO (TorchRL LSTMModule actor and critic, ClipPPOLoss, GAE shifted over the LSTM critic).
# Its hyper-parameters are AgentConfig's defaults, documented field by field in epistrap/config/agent.py
# (32 envs x 64 steps, 10 epochs x 8 minibatches of 16-step sequences, lr 6e-4 annealed, ...).
# gru_ppo, lru_ppo and maxinfo_ppo inherit this file and set only what differs.
defaults: [schema, _self_]
name: lstm_ppo
