# epistrap calibrate output (paper App. B); use with:
#   epistrap evaluate -cd /work/main/epistrap/assets/walker2d_belief_rma_zero_s2 regime=calibrated
defaults: [schema, _self_]
name: passive
tau_low: 0.35
tau_high: 0.7
