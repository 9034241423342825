# Regimes are computed and logged from kappa; the agent does not act on them.
# tau_low / tau_high: RegimeConfig's default null = the env's calibrated thresholds.
defaults: [schema, _self_]
name: passive
