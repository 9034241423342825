# #36: the gear x0.6 cap again, for the two specialists of the fourth session (README.md here,
# "Design 6"): gear06_cap retrained (gear x0.6 from step 0, 3M frames) and the switch
# specialist (gear_switch.sh: +2M frames with the drop at an onset uniform in [0, 300]), on the
# paper grid's 20 gear x0.6 configurations (onset 50) and the nominal C1 of the same sweep.
#   epistrap study benchmarks/results/issue36/study_gear_cap2.yaml
name: gearcap2
dir: /work/runs/study_gearcap2
checkpoints:
  gear06_cap@0: benchmarks/results/issue36/gear06_cap/checkpoint.pt
  gear_switch@0: benchmarks/results/issue36/gear06_cap/gear_switch_checkpoint.pt
sweeps:
  - name: gear
    overrides: [sweep=paper, "+dynamics=gear0_6"]
n_boot: 1000
