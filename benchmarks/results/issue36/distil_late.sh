#!/usr/bin/env bash
# #36 design 6c: design 6a (experiment=distil_gear under randomize=paper_hard, from paper_hard's
# 12M checkpoint) with the cloning term at 0.3 and left out of the first 10 steps of each gear
# shift (agent.distil.after_steps: no policy on observations can tell those steps from nominal
# ones; 6a's term there pulled the nominal gait toward the specialist's), +2M frames, seed 0.
# Rerun to resume from the run dir's checkpoint.
#   RUNS=/work/runs bash benchmarks/results/issue36/distil_late.sh
cd "$(dirname "$0")/../../.." || exit 1
D=${RUNS:-/work/runs}/distil_late_s0
args=(experiment=distil_gear randomize=paper_hard agent.num_envs=32
      agent.distil.expert=benchmarks/results/issue36/gear06_cap/checkpoint.pt
      agent.distil.coeff=0.3 agent.distil.after_steps=10
      agent.total_frames=14000000 agent.checkpoint_interval=500000 agent.keep_checkpoints=true
      progress=false seed=0 experiment.name=distil_late hydra.run.dir="$D")
if [ -f "$D/checkpoint.pt" ]; then args+=(resume="$D/checkpoint.pt")
else args+=(resume=benchmarks/results/issue36/paper_hard/checkpoint.pt); fi
# python -m from the repo root: this checkout's code (a worktree's, when run from one)
exec nice -n 10 "${PYTHON:-python}" -m epistrap.cli train "${args[@]}"
