# epistrap calibrate output (paper App. B); use with:
#   epistrap evaluate -cd /work/main/epistrap/assets/walker2d_robust_gait regime=calibrated
defaults: [schema, _self_]
name: passive
tau_low: 0.25
tau_high: 0.55
