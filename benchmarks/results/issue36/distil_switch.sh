#!/usr/bin/env bash
# #36 design 6d: design 6c (distil_late.sh: the cloning term at 0.3, past the first 10 steps of
# each gear shift, from paper_hard's 12M checkpoint under randomize=paper_hard) with the switch
# specialist as the expert (gear_switch.sh: trained to take the gear drop at any onset in
# [0, 300], where gear06_cap fell once the drop came mid-gait). +2M frames, seed 0.
# Rerun to resume from the run dir's checkpoint. The expert is gear_switch.sh's 5M checkpoint, kept.
#   RUNS=/work/runs bash benchmarks/results/issue36/distil_switch.sh
cd "$(dirname "$0")/../../.." || exit 1
R=${RUNS:-/work/runs}
D=$R/distil_switch_s0
args=(experiment=distil_gear randomize=paper_hard agent.num_envs=32
      agent.distil.expert=benchmarks/results/issue36/gear06_cap/gear_switch_checkpoint.pt
      agent.distil.coeff=0.3 agent.distil.after_steps=10
      agent.total_frames=14000000 agent.checkpoint_interval=500000 agent.keep_checkpoints=true
      progress=false seed=0 experiment.name=distil_switch hydra.run.dir="$D")
if [ -f "$D/checkpoint.pt" ]; then args+=(resume="$D/checkpoint.pt")
else args+=(resume=benchmarks/results/issue36/paper_hard/checkpoint.pt); fi
exec nice -n 10 "${PYTHON:-python}" -m epistrap.cli train "${args[@]}"
