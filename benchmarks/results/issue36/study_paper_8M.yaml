name: issue36
dir: /work/runs/study_issue36
shipped: [robust_single]
checkpoints:
  ppo_long_8M@0: /work/runs/robust_single_long_s0/checkpoints/frames_08003584.pt
sweeps:
  - name: paper
    overrides: [sweep=paper]
n_boot: 1000
