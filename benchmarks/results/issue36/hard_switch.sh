#!/usr/bin/env bash
# #36 design 6h, stage 1: paper_hard's 12M policy (design 4, which walks masks and delays but
# falls in every gear x0.6 episode) trained on under randomize=gear_switch (gear x[0.55, 0.65]
# from an onset in [0, 300], nothing else) — can the gait that handles masks learn low gear when
# gear is the only task? Designs 6f/6g showed the switch specialist's own gait does not learn
# masks, and cloning paper_hard's actions into it breaks it (two gaits). Same agent options as
# gear_switch.sh. +2.5M frames, seed 0. Rerun to resume.
#   RUNS=/work/runs [FRAMES=14500000] bash benchmarks/results/issue36/hard_switch.sh
cd "$(dirname "$0")/../../.." || exit 1
D=${RUNS:-/work/runs}/hard_switch_s0
args=(+randomize=gear_switch agent.collector=lean agent.num_envs=32 agent.rollout_len=128
      agent.total_frames=${FRAMES:-14500000} agent.prev_action=true agent.fall_penalty=200
      agent.gamma=0.995 agent.smooth_coeff=1.0 agent.checkpoint_interval=500000
      agent.keep_checkpoints=true progress=false seed=0 experiment.name=hard_switch
      hydra.run.dir="$D")
if [ -f "$D/checkpoint.pt" ]; then args+=(resume="$D/checkpoint.pt")
else args+=(resume=benchmarks/results/issue36/paper_hard/checkpoint.pt); fi
exec nice -n 10 "${PYTHON:-python}" -m epistrap.cli train "${args[@]}"
