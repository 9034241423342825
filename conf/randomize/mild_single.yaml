# `single` on the mildest stressor of each kind (the mild grid's, conf/sweep/mild.yaml, and the
# representative case's): one masked joint angle, observation noise sigma <= 0.1, a 1-step action
# delay, mass x[1, 1.5], gear x[0.6, 1], friction x[0.5, 1.5]. P(PO only) = 0.3, P(dynamics only)
# = 0.5; the mask and the delay are each 2x as likely as another kind of their half, so each is
# on in ~20 % of episodes. For fine-tuning a nominal agent (README "Reference agents").
defaults: [schema, _self_]
name: mild_single
mode: single
p_observation: 0.3
p_dynamics: 0.5
onset: [0, 300]
observation:
  - {kind: mask, ranges: {n: [1.0, 1.0]}, weight: 2.0}
  - {kind: noise, ranges: {std: [0.0, 0.1]}, weight: 1.0}
dynamics:
  - {kind: action_delay, ranges: {steps: [1.0, 1.0]}, weight: 2.0}
  - {kind: mass, ranges: {scale: [1.0, 1.5]}, weight: 1.0}
  - {kind: friction, ranges: {scale: [0.5, 1.5]}, weight: 1.0}
  - {kind: gear, ranges: {scale: [0.6, 1.0]}, weight: 1.0}
