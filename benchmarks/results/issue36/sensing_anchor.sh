#!/usr/bin/env bash
# #36 design 6i, stage 2: the gear_sensing gait (gear_sensing.sh) widened under
# randomize=paper_hard with its own stage-1 actions as the cloning target on the gear-shifted
# steps and on the masked or delayed ones (agent.distil.other_on=sensing; one gait, two
# anchors), both past each shift's first 10 steps, both coeff 1; nominal, mass and friction are
# PPO's. +FRAMES to 10M, seed 0. Rerun to resume. Design 6j: PRIOR=paper_hard_heavy (gear in
# 23 % of episodes), GEAR_COEFF=3, NAME=sensing_anchor_heavy. SEED (0) names the run
# (NAME_sSEED); GEAR_EXPERT (default: the stage-1 checkpoint) is the gear anchor, e.g. the
# switch specialist benchmarks/results/issue36/gear06_cap/gear_switch_checkpoint.pt (design 6l).
#   RUNS=/work/runs [FRAMES=10000000] bash benchmarks/results/issue36/sensing_anchor.sh
cd "$(dirname "$0")/../../.." || exit 1
NAME=${NAME:-sensing_anchor}
SEED=${SEED:-0}
D=${RUNS:-/work/runs}/${NAME}_s${SEED}
S=${STAGE1:-${RUNS:-/work/runs}/ckpt/gear_sensing.pt}
[ -f "$S" ] || { echo "sensing_anchor.sh: no stage-1 checkpoint $S (run gear_sensing.sh, copy its checkpoint.pt there)" >&2; exit 2; }
args=(experiment=distil_gear randomize="${PRIOR:-paper_hard}" agent.num_envs=32
      agent.distil.expert="${GEAR_EXPERT:-$S}" agent.distil.coeff="${GEAR_COEFF:-1.0}" agent.distil.after_steps=10 agent.distil.other_expert="$S"
      agent.distil.other_coeff=1.0 agent.distil.other_on=sensing
      agent.total_frames=${FRAMES:-10000000} agent.checkpoint_interval=500000
      agent.keep_checkpoints=true progress=false seed="$SEED" experiment.name=$NAME
      hydra.run.dir="$D")
if [ -f "$D/checkpoint.pt" ]; then args+=(resume="$D/checkpoint.pt")
else args+=(resume="$S"); fi
exec nice -n 10 "${PYTHON:-python}" -m epistrap.cli train "${args[@]}"
