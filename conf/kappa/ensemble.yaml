# Frozen bootstrapped ensemble (paper Sec. 2.2): M=5 two-layer MLPs, T_pre=300, C=5, c_tau=0.3,
# MSE over the observed dims: KappaConfig's defaults (epistrap/config/kappa.py).
defaults: [schema, _self_]
name: ensemble
