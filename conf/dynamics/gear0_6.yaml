# @package stressor
# Dynamics half (theta): every actuator's gear x0.6 (a weakened joint / "loose wheel") from stressor.onset on.
# Patches the chosen stressor's dynamics half (the list is replaced, not appended), e.g.
#   epistrap evaluate +stressor=combined +observation=mask1 +dynamics=gear0_6
# Canonical name in run files: gear:0.6
dynamics:
  - {kind: gear, scale: 0.6}
