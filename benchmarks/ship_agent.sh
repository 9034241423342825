#!/usr/bin/env bash
# Ship a trained run as a named reference agent: copy its checkpoint, config, logs and summary
# into epistrap/assets/<folder>/, then calibrate its regime thresholds there (paper App. B).
#   bash benchmarks/ship_agent.sh RUN_DIR NAME        e.g. RUN_DIR=/work/runs/robust_single NAME=robust_single
set -euo pipefail
run=$1; name=$2
folder=$(python -c "from epistrap.paths import AGENTS; print(AGENTS['$name'])")
dest="$(python -c 'from epistrap.paths import assets_dir; print(assets_dir())')/$folder"
mkdir -p "$dest/.hydra"
cp "$run/checkpoint.pt" "$run/train_log.csv" "$run/summary.json" "$dest/"
[ -f "$run/train_episodes.csv" ] && gzip -c "$run/train_episodes.csv" > "$dest/train_episodes.csv.gz"
cp "$run/.hydra/config.yaml" "$run/.hydra/overrides.yaml" "$dest/.hydra/"
epistrap calibrate checkpoint="$name" progress=false hydra.run.dir="$dest/calibrate_run"
mkdir -p "$dest/regime"
cp "$dest/calibrate_run/regime/calibrated.yaml" "$dest/regime/"
cp "$dest/calibrate_run/calibration.csv" "$dest/calibrate_run/calibration.json" "$dest/"
rm -rf "$dest/calibrate_run"
echo "shipped $run as $name -> $dest"
