# Frozen ensemble for sigma_theta + an online ensemble whose disagreement is the IG signal (Sec. 5.1).
# The frozen part is kappa=ensemble's; online_* fields: KappaConfig's defaults (epistrap/config/kappa.py).
defaults: [schema, _self_]
name: dual_ensemble
