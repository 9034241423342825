#!/usr/bin/env bash
# #36 design 6e: the other way round — start from the switch specialist (gear_switch.sh, 5M
# frames: one network that walks at full gear and takes a drop to gear x0.6 mid-gait) and train
# it on under robust_single's recipe and randomize=paper_hard for 2.5M frames, so PPO widens a
# policy that already has the low-gear gait instead of looking for it. Seed 0.
# Rerun to resume from the run dir's checkpoint (the start: gear_switch.sh's 5M checkpoint, kept).
#   RUNS=/work/runs bash benchmarks/results/issue36/switch_broaden.sh
cd "$(dirname "$0")/../../.." || exit 1
R=${RUNS:-/work/runs}
D=$R/switch_broaden_s0
args=(experiment=robust_single randomize=paper_hard agent.collector=lean agent.num_envs=32
      agent.total_frames=7500000 agent.checkpoint_interval=500000 agent.keep_checkpoints=true
      progress=false seed=0 experiment.name=switch_broaden hydra.run.dir="$D")
if [ -f "$D/checkpoint.pt" ]; then args+=(resume="$D/checkpoint.pt")
else args+=(resume=benchmarks/results/issue36/gear06_cap/gear_switch_checkpoint.pt); fi
exec nice -n 10 "${PYTHON:-python}" -m epistrap.cli train "${args[@]}"
