#!/usr/bin/env bash
# #36 design 6f: design 6e (the switch specialist widened by PPO under randomize=paper_hard)
# with the specialist's own actions as the cloning target on gear-shifted steps (agent.trainer=
# ppo_distil, coeff 1, past each shift's first 10 steps): an anchor that keeps the low-gear gait
# while PPO learns the other halves (6e forgot it: its gear <= 0.7 training episodes that lasted
# 1,000 steps fell from 44 % to 9 % in 1.5M frames). +2.5M frames, seed 0. Rerun to resume;
# FRAMES raises the total (design 6f continued: FRAMES=17500000, +10M).
#   RUNS=/work/runs [FRAMES=17500000] bash benchmarks/results/issue36/switch_anchor.sh
cd "$(dirname "$0")/../../.." || exit 1
D=${RUNS:-/work/runs}/switch_anchor_s0
S=benchmarks/results/issue36/gear06_cap/gear_switch_checkpoint.pt
args=(experiment=distil_gear randomize=paper_hard agent.num_envs=32 agent.distil.expert=$S
      agent.distil.coeff=1.0 agent.distil.after_steps=10
      agent.total_frames=${FRAMES:-7500000} agent.checkpoint_interval=500000 agent.keep_checkpoints=true
      progress=false seed=0 experiment.name=switch_anchor hydra.run.dir="$D")
if [ -f "$D/checkpoint.pt" ]; then args+=(resume="$D/checkpoint.pt")
else args+=(resume=$S); fi
exec nice -n 10 "${PYTHON:-python}" -m epistrap.cli train "${args[@]}"
