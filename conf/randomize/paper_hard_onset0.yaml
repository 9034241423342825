# `paper_hard` with half of the stressed episodes' stressors in force from their first step
# (#36, design 4b): under paper_hard every training episode with gear <= 0.7 after a mid-episode
# onset ended in a fall, yet a policy trained on gear x0.6 from the start walks (3,326). Meeting
# a hard half from step 0 lets the randomised policy learn that gait too; the mid-episode onsets
# (the other half) teach the switch. Everything else as paper_hard.
defaults: [paper_hard, _self_]
name: paper_hard_onset0
p_onset_zero: 0.5
