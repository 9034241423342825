# #36 designs 6f continued (switch_anchor.sh stopped at 13.1M of FRAMES=17500000) and 6g (two_anchor.sh) on the
# paper grid (README.md here, "Design 6"), from copies of their checkpoints taken when each run
# had finished (a study keys its sweeps by path, not by the file's content).
#   epistrap study benchmarks/results/issue36/study_distil5.yaml
name: issue36_distil5
dir: /work/runs/study_distil5
checkpoints:
  switch_anchor_13M@0: /work/runs/ckpt/switch_anchor_13M.pt
  two_anchor@0: /work/runs/ckpt/two_anchor.pt
sweeps:
  - name: paper
    overrides: [sweep=paper]
n_boot: 1000
