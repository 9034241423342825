# @package stressor
# Dynamics half (theta): torso mass and inertia x1.5 from stressor.onset on.
# Patches the chosen stressor's dynamics half (the list is replaced, not appended), e.g.
#   epistrap evaluate +stressor=combined +observation=mask1 +dynamics=mass1_5
# Canonical name in run files: mass:1.5
dynamics:
  - {kind: mass, scale: 1.5}
