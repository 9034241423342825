# GRU-PPO: lstm_ppo with TorchRL GRUModule memories (actor and critic), same hyper-parameters.
defaults: [lstm_ppo, _self_]
name: gru_ppo
memory: gru
