# #36 design 5 on the paper grid: randomize=paper_hard_heavy, 10M frames from scratch
# (bash benchmarks/results/issue36/heavy.sh; README.md here, "Design 5").
#   epistrap study benchmarks/results/issue36/study_heavy.yaml
name: issue36_heavy
dir: /work/runs/study_heavy
checkpoints:
  ppo_paper_hard_heavy@0: /work/runs/heavy_s0/checkpoint.pt
sweeps:
  - name: paper
    overrides: [sweep=paper]
n_boot: 1000
