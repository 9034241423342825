# Adaptive regime (paper Table 1): at run time High -> Dynamics Information-Seeking in limp mode,
# Transition -> a milder DIS, Low -> the task policy; MaxInfo-PPO trains its alpha(kappa) /
# delta(kappa) from the same fields. Their values (tau_low / tau_high null = the env's calibrated
# thresholds; alpha, delta, DIS candidates): RegimeConfig's defaults (epistrap/config/regime.py).
defaults: [schema, _self_]
name: adaptive
