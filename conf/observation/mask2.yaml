# @package stressor
# Observation half (PO): the first 2 joint-angle dim(s) read 0 from stressor.onset on.
# Patches the chosen stressor's observation half (the list is replaced, not appended), e.g.
#   epistrap evaluate +stressor=combined +observation=mask2 +dynamics=delay1
# Canonical name in run files: mask:2
observation:
  - {kind: mask, n: 2}
