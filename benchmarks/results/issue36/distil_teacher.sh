#!/usr/bin/env bash
# #36 design 7: the RMA teacher of design 4a (the exact θ as input; teacher_hard.sh, 14.07M
# frames) taught the gear x0.6 specialist's actions on gear-shifted steps (agent.trainer=
# ppo_distil; the expert reads the teacher's first 23 input columns, observation + previous
# action). With θ in its input the teacher can tell a gear shift at its first step, so one
# network may hold both gaits without the term bending the nominal one. +2M frames, seed 0.
# Rerun to resume from the run dir's checkpoint (needs teacher_hard.sh's run dir at first).
#   RUNS=/work/runs bash benchmarks/results/issue36/distil_teacher.sh
cd "$(dirname "$0")/../../.." || exit 1
R=${RUNS:-/work/runs}
D=$R/distil_teacher_s0
args=(experiment=robust_single randomize=paper_hard agent.collector=lean agent.num_envs=32
      agent.belief_input=walker2d agent.belief_teacher=true agent.widen_inputs=true
      agent.trainer=ppo_distil agent.distil.coeff=0.3
      agent.distil.expert=benchmarks/results/issue36/gear06_cap/checkpoint.pt
      agent.total_frames=16070000 agent.checkpoint_interval=500000 agent.keep_checkpoints=true
      progress=false seed=0 experiment.name=distil_teacher hydra.run.dir="$D")
if [ -f "$D/checkpoint.pt" ]; then args+=(resume="$D/checkpoint.pt")
else args+=(resume="$R/teacher_hard_s0/checkpoint.pt"); fi
exec nice -n 10 "${PYTHON:-python}" -m epistrap.cli train "${args[@]}"
