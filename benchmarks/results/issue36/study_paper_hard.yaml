# #36 design 4 on the paper grid: randomize=paper_hard (bash /work/runs/paper_hard.sh, the
# command in README.md here); the shipped robust_single on the same grid and machine is
# `epistrap study families`' sweep of it (the same jobs).
#   epistrap study benchmarks/results/issue36/study_paper_hard.yaml
name: issue36_paper_hard
dir: /work/runs/study_paper_hard
checkpoints:
  # the run's checkpoints, kept here (the run dir is /work/runs/paper_hard_s0); run from the repo root
  ppo_paper_hard@0: benchmarks/results/issue36/paper_hard/checkpoint.pt
  ppo_paper_hard_8M@0: benchmarks/results/issue36/paper_hard/frames_08003584.pt
sweeps:
  - name: paper
    overrides: [sweep=paper]
n_boot: 1000
