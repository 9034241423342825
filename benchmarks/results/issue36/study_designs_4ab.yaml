# #36 designs 4a and 4b on the paper grid, both continued from paper_hard's 12M checkpoint for 4M
# frames (the scripts: README.md here, "Designs 4a and 4b"): 4a the RMA teacher (the exact θ
# as input, evaluated with it: oracle_theta=true), 4b randomize=paper_hard_onset0.
#   epistrap study benchmarks/results/issue36/study_designs_4ab.yaml
name: issue36_designs_4ab
dir: /work/runs/study_designs_4ab
checkpoints:
  ppo_onset0_hard@0: /work/runs/onset0_hard_s0/checkpoint.pt
  teacher_hard@0: /work/runs/teacher_hard_s0/checkpoint.pt
sweeps:
  - name: paper
    agents: [ppo_onset0_hard@0]
    overrides: [sweep=paper]
  - name: paper_oracle
    agents: [teacher_hard@0]
    overrides: [sweep=paper, oracle_theta=true]
n_boot: 1000
