# The graded suite's leaderboard (README "Bring your own agent"): the shipped agents and a
# foreign SB3 model on the three levels x 4 seeds (kappa=dual_ensemble for the probe columns).
#   epistrap study graded --dir outputs/study/graded
defaults: [schema, _self_]
name: graded
shipped: [nominal, robust_single, robust_joint, adaptive]
sources:
  - "sb3:benchmarks/results/suites/sb3_ppo_c4/model.zip+benchmarks/results/suites/sb3_ppo_c4/vecnormalize.pkl"
sweeps:
  - name: graded
    overrides: [sweep=graded, kappa=dual_ensemble]
