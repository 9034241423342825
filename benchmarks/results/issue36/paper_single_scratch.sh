#!/usr/bin/env bash
# #36 next design from scratch: robust_single's recipe under randomize=paper_single, 32 x 128, lean
cd /work/wt-ft
D=/work/runs/paper_single_s0
args=(experiment=robust_single randomize=paper_single agent.collector=lean agent.num_envs=32 agent.total_frames=12000000 agent.checkpoint_interval=500000 agent.keep_checkpoints=true progress=false seed=0 hydra.run.dir=$D)
[ -f $D/checkpoint.pt ] && args+=(resume=$D/checkpoint.pt)
PYTHONPATH=/work/wt-ft exec nice -n 5 /work/main/.venv/bin/epistrap train "${args[@]}"
