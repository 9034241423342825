#!/usr/bin/env bash
# #36 design 6d's expert: the gear x0.6 specialist (gear06_cap, 3M frames, gear x0.6 from step 0)
# trained on for 2M frames under randomize=gear_switch (gear x[0.55, 0.65] from an onset uniform
# in [0, 300]), so it walks at full gear first and takes the drop mid-gait. Same recipe as the
# specialist's command (README.md here, "The gear x0.6 cap"). Rerun to resume.
#   RUNS=/work/runs bash benchmarks/results/issue36/gear_switch.sh
cd "$(dirname "$0")/../../.." || exit 1
D=${RUNS:-/work/runs}/gear_switch_s0
args=(+randomize=gear_switch agent.collector=lean agent.num_envs=32 agent.rollout_len=128
      agent.total_frames=5000000 agent.prev_action=true agent.fall_penalty=200 agent.gamma=0.995
      agent.smooth_coeff=1.0 agent.checkpoint_interval=500000 agent.keep_checkpoints=true
      progress=false seed=0 experiment.name=gear_switch hydra.run.dir="$D")
if [ -f "$D/checkpoint.pt" ]; then args+=(resume="$D/checkpoint.pt")
else args+=(resume=benchmarks/results/issue36/gear06_cap/checkpoint.pt); fi
exec nice -n 10 "${PYTHON:-python}" -m epistrap.cli train "${args[@]}"
