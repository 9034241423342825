#!/usr/bin/env bash
# Issue #21's experiment: agents and run-time DIS variants side by side on one grid, each a
# multirun with its own agent_label into one sweep dir, then one `epistrap analyze` (the
# cross-agent summary, the leaderboard and the identification table of the belief run beside):
#   bash benchmarks/belief_agent/compare.sh OUT [GRID] [VARIANT ...]
# GRID: one argument of multirun overrides, e.g. "sweep=mild seed=0,1" (default sweep=mild).
# VARIANT = LABEL:CHECKPOINT:REGIME[:OVERRIDE,...] (regime passive | adaptive | adaptive_theta;
# e.g. rs.gain:robust_single:adaptive_theta:regime.dis_min_gain=0.2). Resumable: a
# rerun skips complete jobs. Every run reads the shipped belief beside the agent
# (belief=walker2d: time-to-identify, belief gap) and kappa=dual_ensemble (the old DIS's
# ensemble, the probe columns).
set -euo pipefail
out=${1:?OUT}; grid=${2:-sweep=mild}; shift 2 || true
variants=("$@")
[ ${#variants[@]} -gt 0 ] || variants=(
  robust_single:robust_single:passive
  robust_single.dis:robust_single:adaptive
  robust_single.dis_theta:robust_single:adaptive_theta
  belief_agent:belief_agent:passive
  belief_agent.dis_theta:belief_agent:adaptive_theta
)
for v in "${variants[@]}"; do
  IFS=: read -r label ckpt regime extra <<< "$v"
  IFS=, read -r -a extra <<< "${extra:-}"
  # shellcheck disable=SC2086  # GRID is several overrides on purpose
  epistrap multirun $grid checkpoint="$ckpt" agent_label="$label" regime="$regime" \
    belief=walker2d kappa=dual_ensemble probe_candidates=0 episodes=4 "${extra[@]}" --no-analyze \
    hydra.sweep.dir="$out/$label" hydra.launcher.n_jobs=2
done
epistrap analyze "$out"
