# MaxInfo-PPO (#10): LSTM-PPO on R_task + alpha(kappa) IG under E[R_risk - delta(kappa)] <= 0 with a
# PID Lagrangian (epistrap/rl/maxinfo.py). alpha/delta schedules and tau: the regime group.
# lstm_ppo's hyper-parameters; agent.maxinfo.* (IG ensemble, training-time kappa, PID gains:
# OmniSafe CPPOPID's) are MaxInfoConfig's defaults, documented in epistrap/config/agent.py.
defaults: [lstm_ppo, _self_]
name: maxinfo_ppo
trainer: maxinfo_ppo
