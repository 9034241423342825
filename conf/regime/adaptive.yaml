# Adaptive regime (paper Table 1): at run time High -> Dynamics Information-Seeking in limp mode,
# Transition -> a milder DIS, Low -> the task policy; MaxInfo-PPO trains its alpha(kappa) / delta(kappa)
# from the same fields. tau_low / tau_high null = the env's calibrated thresholds.
defaults: [schema, _self_]
name: adaptive
tau_low: null
tau_high: null
alpha_schedule: linear
alpha_max: 1.0
delta_max: 0.2
delta_min: 0.05
dis_candidates: 8
dis_noise: 0.3
limp_scale: 0.8
