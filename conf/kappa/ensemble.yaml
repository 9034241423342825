# Frozen bootstrapped ensemble (paper Sec. 2.2): M=5 two-layer MLPs, T_pre=300, C=5, c_tau=0.3.
defaults: [schema, _self_]
name: ensemble
members: 5
hidden: 64
t_pre: 300
clip_c: 5.0
c_tau: 0.3
mse_dims: observed
