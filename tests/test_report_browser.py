"""report.html opened in a real headless Chromium (#38; epistrap/analysis/report_browser.py):
no console errors, every image decoded, the leaderboard reorders when a header is clicked, the
sections with data present and those without absent, a screenshot written. Skips in one line
where no Chromium (or no Playwright client) is installed; `.ci/run` installs Debian's chromium."""

from __future__ import annotations

import pytest
from analysis_fixtures import build_sweep, suite_sweep

from epistrap.analysis import run_analyze
from epistrap.analysis.report_browser import check_report, why_unavailable

pytestmark = pytest.mark.skipif(why_unavailable() is not None, reason=str(why_unavailable()))


def test_report_opens_cleanly_and_the_leaderboard_sorts(tmp_path):
    out = run_analyze(suite_sweep(tmp_path / "sweep"), n_boot=100)
    shot = tmp_path / "report.png"
    found = check_report(out / "report.html", shot, sort_column=6)  # the L4 column
    assert found["console_errors"] == []
    assert found["images"] and all(ok and width > 0 for _, ok, width in found["images"])
    assert found["leaderboard_before"] == ["a|graded/easy", "a|graded/hard", "b|graded/easy"]
    # one click on L4 sorts ascending by its value (20 %, 30 %, 90 %)
    assert found["leaderboard_after"] == ["b|graded/easy", "a|graded/easy", "a|graded/hard"]
    assert {"headline", "heatmaps", "leaderboard", "figure2", "provenance"} <= set(
        found["sections"]
    )
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 10_000


def test_failed_job_and_no_belief_still_open_cleanly_without_those_sections(tmp_path):
    out = run_analyze(build_sweep(tmp_path / "sweep"), n_boot=100)  # failed jobs, no belief
    found = check_report(out / "report.html", tmp_path / "shot.png")
    assert found["console_errors"] == []
    assert all(ok and width > 0 for _, ok, width in found["images"])
    assert "failed" in found["sections"]
    assert "identification" not in found["sections"] and "seeds" not in found["sections"]
