#!/usr/bin/env bash
# Train the seed families of issue #23 one run after another, resumably:
#   nohup nice -n 19 bash benchmarks/seeds/run_queue.sh /work/runs/seeds > /work/runs/seeds.log 2>&1 &
# Each run lives in RUNS/<recipe>_s<seed>/ and keeps every 100k-frame checkpoint under
# checkpoints/ (agent.keep_checkpoints=true) for the selection rule. A stage whose summary.json
# reports at least its frames is skipped; one with a checkpoint.pt resumes from it, so after a
# kill (session end, SIGTERM) rerunning this script continues where it stopped.
# Recipes: an experiment preset, or `nominal` (the shipped nominal agent's two stages:
# experiment=learning_curve to 1M frames, then resumed to 3M, as README "Reference agents").
# `robust_joint` fine-tunes the nominal run of the same seed (RUNS/nominal_s<seed>/checkpoint.pt)
# as the shipped one fine-tunes the shipped nominal agent. `belief_finetune` fine-tunes the shipped
# robust_single of the same seed for 2M frames more (conf/experiment/belief_finetune.yaml);
# `passive_lstm` is adaptive's passive comparator (robust_single_v1 at 32 x 64, 3M frames).
set -uo pipefail
runs=${1:-/work/runs/seeds}
mkdir -p "$runs"
read -r -a queue <<< "${QUEUE:-robust_single:1 robust_single:2 nominal:2 nominal:3}"

frames_done() {  # frames in DIR/summary.json when its status is ok, else 0
  python -c "import json,sys
try: s=json.load(open(sys.argv[1]+'/summary.json')); print(s['frames'] if s.get('status')=='ok' else 0)
except Exception: print(0)" "$1"
}

stage() {  # stage DIR TARGET_FRAMES OVERRIDES...
  local dir=$1 target=$2; shift 2
  local done; done=$(frames_done "$dir")
  if [ "$done" -ge "$target" ]; then echo "$(date -u +%FT%T) done already: $dir ($done frames)"; return 0; fi
  local args=("$@" agent.keep_checkpoints=true progress=false hydra.run.dir="$dir")
  [ -f "$dir/checkpoint.pt" ] && args+=(resume="$dir/checkpoint.pt")
  echo "$(date -u +%FT%T) start: ${args[*]}"
  epistrap train "${args[@]}" || { local rc=$?; echo "$(date -u +%FT%T) failed (rc $rc): $dir"; return 1; }
}

for item in "${queue[@]}"; do
  recipe=${item%%:*}; seed=${item##*:}; start=()
  dir="$runs/${recipe}_s${seed}"
  if [ "$recipe" = nominal ]; then
    stage "$dir" 1000000 experiment=learning_curve seed="$seed" agent.total_frames=1000000 agent.checkpoint_interval=100000 || continue
    stage "$dir" 3000000 experiment=learning_curve seed="$seed" agent.total_frames=3000000 agent.checkpoint_interval=100000 || continue
  elif [ "$recipe" = robust_joint ]; then
    base="$runs/nominal_s${seed}/checkpoint.pt"
    [ -f "$base" ] || base="nominal@${seed}"  # the shipped seed (nominal@1 is plain `nominal`)
    [ "$seed" = 1 ] && base=nominal
    [ -f "$dir/checkpoint.pt" ] || [ "$(frames_done "$dir")" -gt 0 ] || start=(resume="$base")
    stage "$dir" 6000000 experiment=robust_joint seed="$seed" "${start[@]}" || continue
  elif [ "$recipe" = belief_finetune ]; then
    # robust_single of the same seed (seed 0 = the shipped one) + 2M frames with the belief's input
    base=robust_single; [ "$seed" = 0 ] || base="robust_single@$seed"
    total=$(python -c "import json,sys; from epistrap.paths import agent_dir
print(json.load(open(agent_dir(sys.argv[1]) / 'summary.json'))['frames'] + 2000000)" "$base")
    [ -f "$dir/checkpoint.pt" ] || [ "$(frames_done "$dir")" -gt 0 ] || start=(resume="$base")
    stage "$dir" "$total" experiment=belief_finetune seed="$seed" agent.total_frames="$total" "${start[@]}" || continue
  elif [ "$recipe" = passive_lstm ]; then
    # adaptive's passive comparator (docs/adaptive.md): robust_single_v1 at 32 envs x 64 steps
    stage "$dir" 3000000 experiment=robust_single_v1 agent.num_envs=32 agent.rollout_len=64 seed="$seed" || continue
  else
    total=$(python -c "import yaml,sys; print(yaml.safe_load(open(sys.argv[1]))['agent']['total_frames'])" "conf/experiment/$recipe.yaml")
    stage "$dir" "$total" experiment="$recipe" seed="$seed" || continue
  fi
done
echo "$(date -u +%FT%T) queue finished"
