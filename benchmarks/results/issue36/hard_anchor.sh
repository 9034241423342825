#!/usr/bin/env bash
# #36 design 6h, stage 2: stage 1 (hard_switch.sh: paper_hard's policy taught low gear under
# gear_switch) widened again under randomize=paper_hard with two anchors of one gait family:
# its own stage-1 actions on gear-shifted steps and paper_hard's 12M policy on every other step
# (agent.distil.other_on=unshifted), both past each shift's first 10 steps, both coeff 1.
# +5M frames, seed 0. Rerun to resume.
#   RUNS=/work/runs [FRAMES=19500000] bash benchmarks/results/issue36/hard_anchor.sh
cd "$(dirname "$0")/../../.." || exit 1
D=${RUNS:-/work/runs}/hard_anchor_s0
S=${STAGE1:-${RUNS:-/work/runs}/ckpt/hard_switch.pt}
[ -f "$S" ] || { echo "hard_anchor.sh: no stage-1 checkpoint $S (run hard_switch.sh, copy its checkpoint.pt there)" >&2; exit 2; }
args=(experiment=distil_gear randomize=paper_hard agent.num_envs=32 agent.distil.expert="$S"
      agent.distil.coeff=1.0 agent.distil.after_steps=10
      agent.distil.other_expert=benchmarks/results/issue36/paper_hard/checkpoint.pt
      agent.distil.other_coeff=1.0 agent.distil.other_on=unshifted
      agent.total_frames=${FRAMES:-19500000} agent.checkpoint_interval=500000
      agent.keep_checkpoints=true progress=false seed=0 experiment.name=hard_anchor
      hydra.run.dir="$D")
if [ -f "$D/checkpoint.pt" ]; then args+=(resume="$D/checkpoint.pt")
else args+=(resume="$S"); fi
exec nice -n 10 "${PYTHON:-python}" -m epistrap.cli train "${args[@]}"
