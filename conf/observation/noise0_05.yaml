# @package stressor
# Observation half (PO): independent Gaussian noise (std 0.05) on every observation dim from onset.
# Patches the chosen stressor's observation half (the list is replaced), e.g.
#   epistrap evaluate +stressor=combined +observation=noise0_05 +dynamics=mass1_2
# Canonical name in run files: noise:0.05 (counts as no masked dims in sigma_s)
observation:
  - {kind: noise, std: 0.05}
