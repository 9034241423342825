# #36 design 6f on the paper grid (README.md here, "Design 6"): the switch specialist widened by
# PPO under paper_hard with its own gear actions as the cloning target (switch_anchor.sh).
#   epistrap study benchmarks/results/issue36/study_distil4.yaml
name: issue36_distil4
dir: /work/runs/study_distil4
checkpoints:
  switch_anchor@0: /work/runs/switch_anchor_s0/checkpoint.pt
sweeps:
  - name: paper
    overrides: [sweep=paper]
n_boot: 1000
