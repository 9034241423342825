name: gearcap
dir: /work/runs/study_gearcap
shipped: [robust_single]
checkpoints:
  gear06_cap@0: /work/runs/gear06_cap_s0/checkpoint.pt
sweeps:
  - name: gear
    overrides: [sweep=paper, "+dynamics=gear0_6"]
n_boot: 1000
