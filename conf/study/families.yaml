# The README's families table and thesis rows: every shipped training seed of each reference
# family on the paper grid (120 configurations, 8 paired episodes), analysed together (seed
# aggregates, probabilities of improvement), beside adaptive's run-time half (DIS, 18
# configurations, 4 episodes) and the same checkpoints without it on those configurations — for
# adaptive and robust_gait (#36).
#   epistrap study families --dir outputs/study/families      (was benchmarks/seeds/family_sweeps.sh)
defaults: [schema, _self_]
name: families
shipped: [nominal@*, robust_single@*, robust_joint@*, adaptive@*, belief_finetune@*,
          belief_rma_zero@*, robust_gait@*]
checkpoints:  # adaptive's passive comparator (docs/adaptive.md), one training seed
  passive_lstm@0: benchmarks/results/memories/lstm_robust_single/checkpoint.pt
sweeps:
  - name: paper
    overrides: [sweep=paper]
    analysis: families
  - name: dis
    overrides: [sweep=paper, regime=adaptive, kappa=dual_ensemble, episodes=4, seed=0,
                "+observation=mask1,mask3,mask6"]
    agents: [adaptive, robust_gait]
    label_suffix: .dis
    analysis: families
  - name: nodis4
    overrides: [sweep=paper, episodes=4, seed=0, "+observation=mask1,mask3,mask6"]
    agents: [adaptive, robust_gait]
    label_suffix: .nodis4
    analysis: families
