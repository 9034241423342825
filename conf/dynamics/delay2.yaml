# @package stressor
# Dynamics half (theta): 2-step action delay (FIFO) from stressor.onset on.
# Patches the chosen stressor's dynamics half (the list is replaced, not appended), e.g.
#   epistrap evaluate +stressor=combined +observation=mask1 +dynamics=delay2
# Canonical name in run files: action_delay:2
dynamics:
  - {kind: action_delay, steps: 2}
