# Dynamics Information-Seeking on θ (#21; epistrap/regime/dis_theta.py): the adaptive regime
# with DIS triggered by the belief's uncertainty about the dynamics kind (not by the told σ_s)
# and its candidates scored by their expected information about θ under the belief.
# Needs the belief: epistrap evaluate regime=adaptive_theta belief=walker2d
defaults: [schema, _self_]
name: adaptive
dis_score: theta
dis_trigger: belief
