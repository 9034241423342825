#!/usr/bin/env bash
# #36 design 5: robust_single's recipe under randomize=paper_hard_heavy (gear and mass halves
# 2-3x as often as paper_hard), 32 x 128, lean collector, 10M frames from scratch, seed 0.
# Rerun to resume from the run dir's checkpoint.
#   RUNS=/work/runs bash benchmarks/results/issue36/heavy.sh
cd "$(dirname "$0")/../../.." || exit 1
D=${RUNS:-/work/runs}/heavy_s0
args=(experiment=robust_single randomize=paper_hard_heavy agent.collector=lean agent.num_envs=32
      agent.total_frames=10000000 agent.checkpoint_interval=500000 agent.keep_checkpoints=true
      progress=false seed=0 experiment.name=paper_hard_heavy hydra.run.dir="$D")
[ -f "$D/checkpoint.pt" ] && args+=(resume="$D/checkpoint.pt")
exec nice -n 10 epistrap train "${args[@]}"
