# epistrap calibrate output (paper App. B); use with:
#   epistrap evaluate -cd /work/main/epistrap/assets/walker2d_belief_rma regime=calibrated
defaults: [schema, _self_]
name: passive
tau_low: 0.05
tau_high: 0.35
