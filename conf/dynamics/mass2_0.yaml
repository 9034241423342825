# @package stressor
# Dynamics half (theta): torso mass and inertia x2.0 from stressor.onset on.
# Patches the chosen stressor's dynamics half (the list is replaced, not appended), e.g.
#   epistrap evaluate +stressor=combined +observation=mask1 +dynamics=mass2_0
# Canonical name in run files: mass:2
dynamics:
  - {kind: mass, scale: 2.0}
