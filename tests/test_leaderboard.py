"""The leaderboard (epistrap/analysis/leaderboard.py): one row per agent and suite level with
the losses of known synthetic sweeps, and the probe difference-in-differences."""

from __future__ import annotations

import pandas as pd
import pytest
from analysis_fixtures import suite_sweep

from epistrap.analysis import run_analyze
from epistrap.analysis.leaderboard import probe_did


def test_one_row_per_agent_and_level_with_the_known_losses(tmp_path):
    out = run_analyze(suite_sweep(tmp_path / "sweep"), n_boot=200)
    board = pd.read_csv(out / "leaderboard.csv").set_index(["agent", "suite"])
    assert sorted(board.index) == [("a", "graded/easy"), ("a", "graded/hard"),
                                   ("b", "graded/easy")]  # fmt: skip
    easy, hard, b = (
        board.loc[("a", "graded/easy")],
        board.loc[("a", "graded/hard")],
        board.loc[("b", "graded/easy")],
    )
    assert easy["n_configurations"] == 2 and easy["R_C1"] == pytest.approx(1000)
    assert (easy["L2"], easy["L3"], easy["L4"]) == pytest.approx((0.1, 0.1, 0.3))
    assert easy["S"] == pytest.approx(0.1) and hard["S"] == pytest.approx(0.9 - 0.5)
    assert (b["L4"], b["S"]) == pytest.approx((0.2, 0.0), abs=1e-12)
    assert "## Leaderboard" in (out / "summary.md").read_text()


def test_probe_did_pairs_c4_with_c1_per_episode():
    rows = []
    for cond, (pre, post) in {"C1": (0.4, 0.5), "C4": (0.4, 0.9)}.items():
        for e in range(3):
            rows.append(dict(configuration_id="x", episode=e, condition=cond,
                             probe_rank_pre=pre, probe_rank_post=post + 0.01 * e))  # fmt: skip
    did = probe_did(pd.DataFrame(rows))
    assert list(did.round(12)) == [0.4, 0.4, 0.4]
    assert probe_did(pd.DataFrame(rows).drop(columns="probe_rank_pre")).empty
