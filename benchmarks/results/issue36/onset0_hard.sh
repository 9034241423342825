#!/usr/bin/env bash
# #36 design 4b: paper_hard's 12M checkpoint continued under randomize=paper_hard_onset0 (half
# of the stressed episodes' stressors on from step 0), to 16M frames (stopped at 13.97M in the
# run README.md reports). Rerun to resume from the run dir's checkpoint.
#   RUNS=/work/runs bash benchmarks/results/issue36/onset0_hard.sh
cd "$(dirname "$0")/../../.." || exit 1
D=${RUNS:-/work/runs}/onset0_hard_s0
args=(experiment=robust_single randomize=paper_hard_onset0 agent.collector=lean agent.num_envs=32
      agent.total_frames=16000000 agent.checkpoint_interval=500000 agent.keep_checkpoints=true
      progress=false seed=0 experiment.name=onset0_hard hydra.run.dir="$D")
if [ -f "$D/checkpoint.pt" ]; then args+=(resume="$D/checkpoint.pt")
else args+=(resume=benchmarks/results/issue36/paper_hard/checkpoint.pt); fi
exec nice -n 10 epistrap train "${args[@]}"
