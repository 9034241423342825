#!/usr/bin/env bash
# #36 design 6g: design 6f (the switch specialist widened by PPO under randomize=paper_hard, its
# own actions the cloning target on gear-shifted steps) with a second expert: paper_hard's 12M
# policy (design 4, which walks masks and 2-3-step delays that 6f had not learnt) on the steps
# where an observation stressor or an action delay is in force and no gear shift is
# (agent.distil.other_on=sensing), both past each shift's first 10 steps, both coeff 1.
# From the switch specialist (5M) to 12.5M frames, seed 0. Rerun to resume.
#   RUNS=/work/runs [FRAMES=12500000] bash benchmarks/results/issue36/two_anchor.sh
cd "$(dirname "$0")/../../.." || exit 1
D=${RUNS:-/work/runs}/two_anchor_s0
S=benchmarks/results/issue36/gear06_cap/gear_switch_checkpoint.pt
args=(experiment=distil_gear randomize=paper_hard agent.num_envs=32 agent.distil.expert=$S
      agent.distil.coeff=1.0 agent.distil.after_steps=10
      agent.distil.other_expert=benchmarks/results/issue36/paper_hard/checkpoint.pt
      agent.distil.other_coeff=1.0 agent.distil.other_on=sensing
      agent.total_frames=${FRAMES:-12500000} agent.checkpoint_interval=500000
      agent.keep_checkpoints=true progress=false seed=0 experiment.name=two_anchor
      hydra.run.dir="$D")
if [ -f "$D/checkpoint.pt" ]; then args+=(resume="$D/checkpoint.pt")
else args+=(resume=$S); fi
exec nice -n 10 "${PYTHON:-python}" -m epistrap.cli train "${args[@]}"
