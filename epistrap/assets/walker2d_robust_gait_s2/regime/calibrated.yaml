# epistrap calibrate output (paper App. B); use with:
#   epistrap evaluate -cd /work/main/epistrap/assets/walker2d_robust_gait_s2 regime=calibrated
defaults: [schema, _self_]
name: passive
tau_low: 1.05
tau_high: 1.35
