# #36 designs 6d and 6e on the paper grid (README.md here, "Design 6"): 6d the distil term
# (0.3, past the first 10 steps of each shift) with the switch specialist as the expert
# (distil_switch.sh); 6e the switch specialist widened by PPO under paper_hard (switch_broaden.sh).
#   epistrap study benchmarks/results/issue36/study_distil3.yaml
name: issue36_distil3
dir: /work/runs/study_distil3
checkpoints:
  distil_switch@0: /work/runs/distil_switch_s0/checkpoint.pt
  switch_broaden@0: /work/runs/switch_broaden_s0/checkpoint.pt
sweeps:
  - name: paper
    overrides: [sweep=paper]
n_boot: 1000
