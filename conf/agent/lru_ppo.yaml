# LRU-PPO: lstm_ppo with Linear Recurrent Unit memories (epistrap/policy/lru.py), same
# hyper-parameters.
defaults: [lstm_ppo, _self_]
name: lru_ppo
memory: lru
