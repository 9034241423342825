#!/usr/bin/env bash
# #36 design 4: robust_single's recipe under randomize=paper_hard, 32 x 128, lean, 12M frames
# resume: rerun this script (it resumes from the run dir's checkpoint.pt)
cd /work/wt-hard
D=/work/runs/paper_hard_s0
args=(experiment=robust_single randomize=paper_hard agent.collector=lean agent.num_envs=32 agent.total_frames=12000000 agent.checkpoint_interval=500000 agent.keep_checkpoints=true progress=false seed=0 hydra.run.dir=$D)
[ -f $D/checkpoint.pt ] && args+=(resume=$D/checkpoint.pt)
exec nice -n 15 /work/main/.venv/bin/python -m epistrap.cli train "${args[@]}"
