# #36 design 6i on the paper grid (README.md here, "Design 6i"): stage 1 (gear_sensing.sh, 7M
# from scratch) and stage 2 (sensing_anchor.sh, widened under paper_hard to 12M with its own
# gear and sensing actions as anchors), and 6j (stage 2 under paper_hard_heavy with the gear
# anchor at coeff 3, to 11M), from copies of their checkpoints (a study keys its
# sweeps by path, not by the file's content).
#   epistrap study benchmarks/results/issue36/study_distil6.yaml
name: issue36_distil6
dir: /work/runs/study_distil6
checkpoints:
  sensing_anchor@0: /work/runs/ckpt/sensing_anchor_12M.pt
  gear_sensing@0: /work/runs/ckpt/gear_sensing.pt
  sensing_anchor_heavy@0: /work/runs/ckpt/sensing_anchor_heavy_11M.pt
sweeps:
  - name: paper
    overrides: [sweep=paper]
n_boot: 1000
