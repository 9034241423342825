# #36 designs 6c and 7 on the paper grid (README.md here, "Design 6"): 6c the distil term at 0.3
# past each gear shift's first 10 steps (distil_late.sh); 7 the RMA teacher (exact θ as input,
# evaluated with it: oracle_theta=true) taught the specialist's actions (distil_teacher.sh).
#   epistrap study benchmarks/results/issue36/study_distil2.yaml
name: issue36_distil2
dir: /work/runs/study_distil2
checkpoints:
  distil_late@0: /work/runs/distil_late_s0/checkpoint.pt
  distil_teacher@0: /work/runs/distil_teacher_s0/checkpoint.pt
sweeps:
  - name: paper
    agents: [distil_late@0]
    overrides: [sweep=paper]
  - name: paper_oracle
    agents: [distil_teacher@0]
    overrides: [sweep=paper, oracle_theta=true]
n_boot: 1000
