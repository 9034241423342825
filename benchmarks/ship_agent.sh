#!/usr/bin/env bash
# Ship a trained run as a named reference agent: copy its checkpoint, config, logs and summary
# into epistrap/assets/<folder>/, then calibrate its regime thresholds there (paper App. B).
#   bash benchmarks/ship_agent.sh RUN_DIR NAME [CHECKPOINT]
#     e.g. RUN_DIR=/work/runs/robust_single NAME=robust_single
# CHECKPOINT (optional): one of the run's saved checkpoints (benchmarks/select_checkpoint.py's
# pick) instead of RUN_DIR/checkpoint.pt; train_log.csv and train_episodes.csv are then cut at its
# frames and summary.json names it (selected_checkpoint_frames, run_frames).
set -euo pipefail
run=$1; name=$2; ckpt=${3:-$run/checkpoint.pt}
[ -f "$ckpt" ] || { echo "ship_agent: no such checkpoint: $ckpt" >&2; exit 2; }
folder=$(python -c "from epistrap.paths import AGENTS; print(AGENTS['$name'])")
dest="$(python -c 'from epistrap.paths import assets_dir; print(assets_dir())')/$folder"
mkdir -p "$dest/.hydra"
cp "$ckpt" "$dest/checkpoint.pt"
python - "$run" "$dest" "$ckpt" <<'PY'
import json, sys
from pathlib import Path
import pandas as pd
from epistrap.agents.checkpoint import load_checkpoint
run, dest, ckpt = (Path(a) for a in sys.argv[1:])
frames = int(load_checkpoint(ckpt)["frames"])
log = pd.read_csv(run / "train_log.csv")
log[log.frames <= frames].to_csv(dest / "train_log.csv", index=False)
if (run / "train_episodes.csv").is_file():
    eps = pd.read_csv(run / "train_episodes.csv")
    eps[eps.frames <= frames].to_csv(dest / "train_episodes.csv.gz", index=False)
summary = json.loads((run / "summary.json").read_text())
kept = log[(log.frames <= frames) & (log.episodes > 0)].tail(10)
summary.update(run_frames=summary.get("frames"), frames=frames, selected_checkpoint_frames=frames,
               final_return_mean_last10=float(kept.episode_return_mean.mean()) if len(kept) else None,
               checkpoint=str(dest / "checkpoint.pt"))
(dest / "summary.json").write_text(json.dumps(summary, indent=2))
PY
cp "$run/.hydra/config.yaml" "$run/.hydra/overrides.yaml" "$dest/.hydra/"
epistrap calibrate checkpoint="$name" progress=false hydra.run.dir="$dest/calibrate_run"
mkdir -p "$dest/regime"
cp "$dest/calibrate_run/regime/calibrated.yaml" "$dest/regime/"
cp "$dest/calibrate_run/calibration.csv" "$dest/calibrate_run/calibration.json" "$dest/"
rm -rf "$dest/calibrate_run"
echo "shipped $ckpt ($run) as $name -> $dest"
