name: issue36_scratch
dir: /work/runs/study_issue36
shipped: [robust_single]
checkpoints:
  ppo_long_8M@0: /work/runs/robust_single_long_s0/checkpoints/frames_08003584.pt
  ppo_paper_single_ft@0: /work/runs/ft_paper_single_s0/checkpoint.pt
  ppo_paper_single_scratch@0: /work/runs/paper_single_s0/checkpoint.pt
sweeps:
  - name: paper
    overrides: [sweep=paper]
n_boot: 1000
