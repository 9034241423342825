# @package stressor
# Dynamics half (theta): every actuator's gear x0.8 from stressor.onset on (a mild weak joint).
# Patches the chosen stressor's dynamics half (the list is replaced, not appended), e.g.
#   epistrap evaluate +stressor=combined +observation=mask1 +dynamics=gear0_8
# Canonical name in run files: gear:0.8
dynamics:
  - {kind: gear, scale: 0.8}
