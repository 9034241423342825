# @package stressor
# Dynamics half (theta): sliding friction of every geom x0.5 from stressor.onset on.
# Patches the chosen stressor's dynamics half (the list is replaced, not appended), e.g.
#   epistrap evaluate +stressor=combined +observation=mask1 +dynamics=friction0_5
# Canonical name in run files: friction:0.5
dynamics:
  - {kind: friction, scale: 0.5}
