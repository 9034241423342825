# MaxInfo-PPO (#10): LSTM-PPO on R_task + alpha(kappa) IG under E[R_risk - delta(kappa)] <= 0 with a
# PID Lagrangian (epistrap/agents/maxinfo.py). alpha/delta schedules and tau: the regime group.
defaults: [schema, _self_]
name: maxinfo_ppo
trainer: maxinfo_ppo
recurrent: true
lstm_hidden: 64
mlp_hidden: [64, 64]
total_frames: 1000000
num_envs: 32
rollout_len: 64
seq_len: 16
epochs: 10
num_minibatches: 8
lr: 6.0e-4
anneal_lr: true
gamma: 0.99
lmbda: 0.95
clip_epsilon: 0.2
entropy_coeff: 0.0
critic_coeff: 0.5
max_grad_norm: 0.5
impl: fused
checkpoint_interval: 100000
collector: sync
maxinfo:
  ig_members: 5        # online probabilistic ensemble (MaxInfoRL IG)
  ig_hidden: 128
  ig_lr: 1.0e-3
  ig_steps: 20         # AdamW steps per batch
  ig_batch: 256
  ig_buffer: 50000
  kappa_refit_every: 25   # batches between re-fits of the training-time kappa ensemble
  kappa_t_pre: 3000        # nominal transitions per fit (evaluate's T_pre is 300)
  kappa_epochs: 40
  cost_critic_coeff: 0.5
  pid_every: 10        # batches per lambda update (~ OmniSafe's 20k-step epoch)
  constraint_warmup_frames: 0   # frames before the first lambda update
  pid_kp: 0.1          # OmniSafe CPPOPID defaults
  pid_ki: 0.01
  pid_kd: 0.01
  pid_d_delay: 10
  pid_ema: 0.95
  lambda_init: 0.001
  lambda_max: 100.0
  cost_horizon: 1000   # PID error in cost per 1000 steps
