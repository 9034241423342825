# @package stressor
# Observation half (PO): the first 6 joint-angle dim(s) read 0 from stressor.onset on.
# Patches the chosen stressor's observation half (the list is replaced, not appended), e.g.
#   epistrap evaluate +stressor=combined +observation=mask6 +dynamics=delay1
# Canonical name in run files: mask:6
observation:
  - {kind: mask, n: 6}
