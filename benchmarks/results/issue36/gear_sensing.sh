#!/usr/bin/env bash
# #36 design 6i, stage 1: a gait formed from scratch under randomize=gear_sensing (a gear drop
# in 3 of 4 episodes, else a 1-3-step delay; a mask of 1-6 angles in half; onset [0, 300], 0 in
# 30 %), robust_single's options, 32 x 128, lean. FRAMES (default 5M), seed 0. Rerun to resume.
# Design 6k: PRIOR=gear_sensing_wide NAME=gear_sensing_wide (nominal, mass, friction, noise too).
#   RUNS=/work/runs [FRAMES=5000000] [PRIOR=gear_sensing NAME=gear_sensing] bash benchmarks/results/issue36/gear_sensing.sh
cd "$(dirname "$0")/../../.." || exit 1
NAME=${NAME:-gear_sensing}
D=${RUNS:-/work/runs}/${NAME}_s0
args=(+randomize="${PRIOR:-gear_sensing}" agent.collector=lean agent.num_envs=32 agent.rollout_len=128
      agent.total_frames=${FRAMES:-5000000} agent.prev_action=true agent.fall_penalty=200
      agent.gamma=0.995 agent.smooth_coeff=1.0 agent.checkpoint_interval=500000
      agent.keep_checkpoints=true progress=false seed=0 experiment.name=$NAME
      hydra.run.dir="$D")
[ -f "$D/checkpoint.pt" ] && args+=(resume="$D/checkpoint.pt")
exec nice -n 10 "${PYTHON:-python}" -m epistrap.cli train "${args[@]}"
