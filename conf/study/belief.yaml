# The belief-conditioned designs (#21) against robust_single on the paper grid, analysed
# together (identification of θ when the jobs read the belief: belief=walker2d beside each).
#   epistrap study belief --dir outputs/study/belief          (was benchmarks/belief_agent/compare.sh)
defaults: [schema, _self_]
name: belief
shipped: [robust_single@*, belief_agent, belief_finetune@*, belief_rma, belief_rma_zero@*]
sweeps:
  - name: paper
    overrides: [sweep=paper, belief=walker2d]
