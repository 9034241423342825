#!/usr/bin/env bash
# Issue #23's cross-family experiment: every shipped seed of every family on the paper grid,
# one multirun per family into OUT/<family>/, then one `epistrap analyze OUT`:
#   nohup bash benchmarks/seeds/family_sweeps.sh /work/runs/families > /work/runs/families.log 2>&1 &
#   bash benchmarks/seeds/family_sweeps.sh OUT nominal adaptive_dis   # some stages only
# Stages (default: all, in this order):
#   adaptive nominal robust_single robust_joint belief_finetune belief_rma_zero — each family's
#     shipped seeds with its default (passive) run-time regime, 8 paired episodes per condition;
#   passive_lstm — adaptive's passive comparator (docs/adaptive.md: robust_single_v1 at 32 x 64,
#     3M frames, one training seed: benchmarks/results/memories/lstm_robust_single/), labelled
#     passive_lstm@0, as the families;
#   adaptive_dis — the adaptive family with its run-time half (regime=adaptive, the online
#     ensemble's DIS, kappa=dual_ensemble), labelled adaptive.dis@SEED so the analysis groups it
#     as a family of its own; on DIS_GRID (default `seed=0 +observation=mask1,mask3,mask6`: 18
#     of the grid's configurations, evaluation seed 0) with 4 paired episodes, as a DIS job
#     costs ~3x a passive one. The analysis compares families on the configurations both have;
#   adaptive_nodis4 — the same checkpoints, grid and 4 episodes without DIS (adaptive.nodis4@SEED),
#     so DIS vs no DIS is paired episode by episode.
# A family's seeds are read from the install (epistrap.paths.family_seeds). Resumable: rerun with
# the same OUT and complete jobs are skipped. ANALYZE=0 skips the final analysis; it goes to
# ANALYSIS_OUT (default OUT-analysis).
set -euo pipefail
out=${1:?OUT}; shift || true
stages=("$@")
[ ${#stages[@]} -gt 0 ] || stages=(adaptive nominal robust_single robust_joint belief_finetune belief_rma_zero passive_lstm adaptive_dis adaptive_nodis4)

ids() {  # ids FAMILY -> comma-separated shipped agent ids (nominal,nominal@2,nominal@3)
  python -c "import sys; from epistrap.paths import agent_id, family_seeds
print(','.join(agent_id(sys.argv[1], s) for s in family_seeds(sys.argv[1])))" "$1"
}

dis_grid_sweeps() {  # dis_grid_sweeps STAGE LABEL OVERRIDES...: each adaptive seed on DIS_GRID
  local stage=$1 label=$2; shift 2
  for seed in $(python -c "from epistrap.paths import family_seeds; print(*family_seeds('adaptive'))"); do
    # shellcheck disable=SC2086  # DIS_GRID is several overrides on purpose
    epistrap multirun checkpoint="adaptive@$seed" agent_label="$label@$seed" episodes=4 "$@" \
      ${DIS_GRID:-seed=0 +observation=mask1,mask3,mask6} --no-analyze \
      hydra.sweep.dir="$out/$stage/s$seed"
  done
}

for stage in "${stages[@]}"; do
  echo "$(date -u +%FT%T) stage $stage"
  if [ "$stage" = adaptive_dis ]; then
    dis_grid_sweeps adaptive_dis adaptive.dis regime=adaptive kappa=dual_ensemble
  elif [ "$stage" = adaptive_nodis4 ]; then
    dis_grid_sweeps adaptive_nodis4 adaptive.nodis4
  elif [ "$stage" = passive_lstm ]; then
    epistrap multirun checkpoint=benchmarks/results/memories/lstm_robust_single/checkpoint.pt \
      agent_label=passive_lstm@0 --no-analyze hydra.sweep.dir="$out/passive_lstm"
  else
    epistrap multirun "checkpoint=$(ids "$stage")" --no-analyze hydra.sweep.dir="$out/$stage"
  fi
done
echo "$(date -u +%FT%T) sweeps finished"
[ "${ANALYZE:-1}" = 0 ] || epistrap analyze "$out" --out "${ANALYSIS_OUT:-$out-analysis}"
