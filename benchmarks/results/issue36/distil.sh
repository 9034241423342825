#!/usr/bin/env bash
# #36 design 6: robust_single's recipe with the gear x0.6 specialist's greedy actions as a
# behaviour-cloning target on every gear-shifted step (experiment=distil_gear,
# epistrap/rl/distil.py), from paper_hard's 12M checkpoint, +3M frames, seed 0.
# PRIOR=paper_hard (6a, default) or paper_hard_heavy (6b). Rerun to resume from the run dir's
# checkpoint.
#   RUNS=/work/runs PRIOR=paper_hard bash benchmarks/results/issue36/distil.sh
cd "$(dirname "$0")/../../.." || exit 1
PRIOR=${PRIOR:-paper_hard}
D=${RUNS:-/work/runs}/distil_${PRIOR}_s0
args=(experiment=distil_gear randomize="$PRIOR" agent.num_envs=32
      agent.distil.expert=benchmarks/results/issue36/gear06_cap/checkpoint.pt
      agent.total_frames=15000000 agent.checkpoint_interval=500000 agent.keep_checkpoints=true
      progress=false seed=0 experiment.name="distil_$PRIOR" hydra.run.dir="$D")
if [ -f "$D/checkpoint.pt" ]; then args+=(resume="$D/checkpoint.pt")
else args+=(resume=benchmarks/results/issue36/paper_hard/checkpoint.pt); fi
# python -m from the repo root: this checkout's code (a worktree's, when run from one)
exec nice -n 10 "${PYTHON:-python}" -m epistrap.cli train "${args[@]}"
