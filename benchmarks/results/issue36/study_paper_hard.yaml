# #36 design 4 on the paper grid: randomize=paper_hard (bash /work/runs/paper_hard.sh, the
# command in README.md here); the shipped robust_single on the same grid and machine is
# `epistrap study families`' sweep of it (the same jobs).
#   epistrap study benchmarks/results/issue36/study_paper_hard.yaml
name: issue36_paper_hard
dir: /work/runs/study_paper_hard
checkpoints:
  # the 12M checkpoint is kept here (run from the repo root); the 8M snapshot only in the run dir
  ppo_paper_hard@0: benchmarks/results/issue36/paper_hard/checkpoint.pt
  ppo_paper_hard_8M@0: /work/runs/paper_hard_s0/checkpoints/frames_08003584.pt
sweeps:
  - name: paper
    overrides: [sweep=paper]
n_boot: 1000
