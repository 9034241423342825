#!/usr/bin/env bash
# The committed reports of the README's results (docs/reports/), rebuilt from the analysis dirs
# under benchmarks/results/ with `epistrap report` (figures downsampled to 560 px), and the two
# screenshots the README shows, taken by the browser test's code (--screenshot checks the page).
#   bash benchmarks/reports/build.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
R=benchmarks/results D=docs/reports
epistrap report $R/seeds/families_paper_mj42 --max-width 560 --out $D/families_paper.html \
  --screenshot $D/families_paper_headline.png --section headline
epistrap report $R/suites/graded_board --max-width 560 --out $D/graded_board.html \
  --screenshot $D/graded_board_leaderboard.png --section leaderboard
epistrap report $R/seeds/families_belief_rma_zero --max-width 560 --out $D/families_belief_rma_zero.html
epistrap report $R/seeds/dis_paired_mj42 --max-width 560 --out $D/dis_paired.html
epistrap report $R/paper_sweep --max-width 560 --out $D/paper_sweep_nominal.html
epistrap report $R/mild_sweep --max-width 560 --out $D/mild_sweep_nominal.html
epistrap report $R/agents_sweep --max-width 560 --out $D/agents_sweep.html
epistrap report $R/seeds/families_gait_mj42 --max-width 560 --out $D/families_gait.html
