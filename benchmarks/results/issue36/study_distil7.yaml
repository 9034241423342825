# #36 designs 6j continued and 6k on the paper grid (README.md here, "Designs 6j continued and
# 6k"): 6j (sensing_anchor.sh with PRIOR=paper_hard_heavy GEAR_COEFF=3) continued from 14.5M to
# 20M frames, and 6k (gear_sensing.sh with PRIOR=gear_sensing_wide, one stage from scratch,
# stopped at 5.3M: its gear episodes never lasted), from copies of their checkpoints (a study
# keys its sweeps by path, not by the file's content).
#   epistrap study benchmarks/results/issue36/study_distil7.yaml
name: issue36_distil7
dir: /work/runs/study_distil7
checkpoints:
  sensing_anchor_heavy_20M@0: /work/runs/ckpt/sensing_anchor_heavy_20M.pt
  gear_sensing_wide_5M@0: /work/runs/ckpt/gear_sensing_wide_5M.pt
sweeps:
  - name: paper
    overrides: [sweep=paper]
n_boot: 1000
