# Frozen ensemble for sigma_theta + an online ensemble whose disagreement is the IG signal (Sec. 5.1).
defaults: [schema, _self_]
name: dual_ensemble
members: 5
hidden: 64
t_pre: 300
clip_c: 5.0
c_tau: 0.3
mse_dims: observed
