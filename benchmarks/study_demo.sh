#!/usr/bin/env bash
# Issue #37's demo of `epistrap study` (conf/study/demo.yaml: an 8k-frame PPO recipe x 3 training
# seeds against the shipped nominal and robust_single on the tiny grid), from empty directories:
#   1. straight/  the study uninterrupted: its log, status table and analysis;
#   2. killed/    the same study sent SIGTERM during its sweep stage, a process check a minute
#                 later, then resumed by the command it printed: its tables against straight/'s;
#   3. submitit/  the study through submitit's local executor with one training job SIGKILLed:
#                 its status table (failed, with the reason), then the rerun and what it ran.
#   bash benchmarks/study_demo.sh OUT        (OUT empty or new; a few minutes on two cores)
set -uo pipefail
OUT=${1:?OUT}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
for d in straight killed submitit; do
  [ -e "$OUT/$d" ] && { echo "study_demo: $OUT/$d exists; give an empty OUT" >&2; exit 2; }
done

# the pids of processes whose command line names $1 (the study's own dir), this shell excluded
pids_with() { pgrep -f -- "$1" | grep -vx "$$" || true; }
wait_for() { local t=0; until compgen -G "$1" > /dev/null; do sleep 1; t=$((t + 1)); [ $t -gt 600 ] && return 1; done; }

echo "== 1. straight: epistrap study demo --dir $OUT/straight"
epistrap study demo --dir "$OUT/straight" > "$OUT/straight.log" 2>&1
echo "exit $?"; tail -n 2 "$OUT/straight.log"
epistrap study demo status --dir "$OUT/straight" | tee "$OUT/straight_status.txt"

echo "== 2. killed: SIGTERM once the sweep stage has started"
epistrap study demo --dir "$OUT/killed" > "$OUT/killed.log" 2>&1 &
STUDY=$!
wait_for "$OUT/killed/sweeps/*/*"
sleep 3
kill -TERM $STUDY
wait $STUDY
echo "exit $? (128 + 15 = 143 expected)"
grep -E "interrupted|resume:" "$OUT/killed.log"
sleep 60
left=$(pids_with "$OUT/killed")
echo "processes naming $OUT/killed a minute later: ${left:-none}"
epistrap study demo status --dir "$OUT/killed" | tee "$OUT/killed_status_interrupted.txt"
resume=$(grep -o "resume: .*" "$OUT/killed.log" | tail -n 1 | cut -d' ' -f2-)
echo "resuming: $resume"
eval "$resume" > "$OUT/killed_resume.log" 2>&1
echo "exit $?"; grep -c " done in " "$OUT/killed_resume.log" | sed 's/^/jobs run by the resume: /'
epistrap study demo status --dir "$OUT/killed" > "$OUT/killed_status.txt"
for f in safety_metrics.csv interaction_effects.csv leaderboard.csv; do
  a=$(find "$OUT/straight/analysis" -name "$f" | head -n 1)
  b=$(find "$OUT/killed/analysis" -name "$f" | head -n 1)
  if cmp -s "$a" "$b"; then echo "$f: identical to the uninterrupted run"; else echo "$f: DIFFERS"; fi
done

echo "== 3. submitit_local, train/ppo8k_s1 SIGKILLed"
epistrap study demo launcher=submitit_local --dir "$OUT/submitit" > "$OUT/submitit.log" 2>&1 &
STUDY=$!
wait_for "$OUT/submitit/train/ppo8k_s1/train_log.csv"
victims=$(pids_with "hydra.run.dir=$OUT/submitit/train/ppo8k_s1")
echo "SIGKILL to the training process(es) of train/ppo8k_s1: $victims"
[ -n "$victims" ] && kill -KILL $victims
wait $STUDY
echo "exit $?"
epistrap study demo status launcher=submitit_local --dir "$OUT/submitit" | tee "$OUT/submitit_status_failed.txt"
echo "rerun:"
epistrap study demo launcher=submitit_local --dir "$OUT/submitit" > "$OUT/submitit_rerun.log" 2>&1
echo "exit $?"; grep " done in " "$OUT/submitit_rerun.log" | sed 's/.* · \([^ ]*\) done in.*/  ran \1/'
epistrap study demo status launcher=submitit_local --dir "$OUT/submitit" > "$OUT/submitit_status.txt"
left=$(pids_with "$OUT/")
echo "processes naming $OUT at the end: ${left:-none}"
