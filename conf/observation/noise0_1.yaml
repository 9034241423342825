# @package stressor
# Observation half (PO): independent Gaussian noise (std 0.1) on every observation dim from onset.
# Patches the chosen stressor's observation half (the list is replaced), e.g.
#   epistrap evaluate +stressor=combined +observation=noise0_1 +dynamics=delay1
# Canonical name in run files: noise:0.1 (counts as no masked dims in sigma_s)
observation:
  - {kind: noise, std: 0.1}
