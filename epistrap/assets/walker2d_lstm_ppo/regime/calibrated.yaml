# epistrap calibrate output (paper App. B); use with:
#   epistrap evaluate -cd epistrap/assets/walker2d_lstm_ppo regime=calibrated
defaults: [schema, _self_]
name: passive
tau_low: 0.2
tau_high: 1.35
