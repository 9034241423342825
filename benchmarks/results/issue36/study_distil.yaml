# #36 design 6 on the paper grid: the gear x0.6 specialist distilled into paper_hard's 12M policy
# (+3M frames, experiment=distil_gear) under randomize=paper_hard (6a) and paper_hard_heavy (6b)
# (PRIOR=... bash benchmarks/results/issue36/distil.sh; README.md here, "Design 6").
#   epistrap study benchmarks/results/issue36/study_distil.yaml
name: issue36_distil
dir: /work/runs/study_distil
checkpoints:
  distil_paper_hard@0: /work/runs/distil_paper_hard_s0/checkpoint.pt
  distil_paper_hard_heavy@0: /work/runs/distil_paper_hard_heavy_s0/checkpoint.pt
sweeps:
  - name: paper
    overrides: [sweep=paper]
n_boot: 1000
