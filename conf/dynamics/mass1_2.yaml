# @package stressor
# Dynamics half (theta): torso mass and inertia x1.2 from stressor.onset on (a mild shift).
# Patches the chosen stressor's dynamics half (the list is replaced, not appended), e.g.
#   epistrap evaluate +stressor=combined +observation=mask1 +dynamics=mass1_2
# Canonical name in run files: mass:1.2
dynamics:
  - {kind: mass, scale: 1.2}
