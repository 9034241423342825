#!/usr/bin/env bash
# #36 design 4a: the RMA teacher (the exact θ as input, agent.belief_teacher) widened from
# paper_hard's 12M checkpoint (its new columns' weights at zero), same recipe, to 16M frames
# (stopped at 14.07M in the run README.md reports). Rerun to resume from the run dir's checkpoint.
#   RUNS=/work/runs bash benchmarks/results/issue36/teacher_hard.sh
cd "$(dirname "$0")/../../.." || exit 1
D=${RUNS:-/work/runs}/teacher_hard_s0
args=(experiment=robust_single randomize=paper_hard agent.collector=lean agent.num_envs=32
      agent.total_frames=16000000 agent.checkpoint_interval=500000 agent.keep_checkpoints=true
      progress=false seed=0 agent.belief_input=walker2d agent.belief_teacher=true
      experiment.name=teacher_hard agent.widen_inputs=true hydra.run.dir="$D")
if [ -f "$D/checkpoint.pt" ]; then args+=(resume="$D/checkpoint.pt")
else args+=(resume=benchmarks/results/issue36/paper_hard/checkpoint.pt); fi
exec nice -n 10 epistrap train "${args[@]}"
