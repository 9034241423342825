"""report.html (epistrap/analysis/report_html*.py, #38) without a browser: built by every
analysis, self-contained, each section present exactly when its data is, numbers read from
the analysis CSVs, and `epistrap report`'s one-line errors."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pandas as pd
import pytest
from analysis_fixtures import build_sweep, paired, write_job

from epistrap.analysis import run_analyze
from epistrap.analysis.report_html import write_report
from epistrap.analysis.report_html_sections import wilson


def _sections(page: str) -> list[str]:
    return re.findall(r'<section id="([a-z0-9-]+)"', page)


def _two_agent_sweep(root):
    """Agents a (R_C1 1000, two configurations) and b (R_C1 2000, one), no belief columns."""
    for i, (agent, seed, r) in enumerate([("a", 0, (1000, 900, 900, 700)),
                                          ("a", 1, (1000, 800, 700, 100)),
                                          ("b", 0, (2000, 1800, 1800, 1600))]):  # fmt: skip
        write_job(root, str(i), cid=f"walker2d|mask:1|action_delay:1|seed{seed}|{agent}",
                  seed=seed, returns=paired(*r), agent=agent)  # fmt: skip
    return root


def test_every_analysis_writes_a_self_contained_report(tmp_path):
    out = run_analyze(build_sweep(tmp_path / "sweep"), n_boot=100)
    page = (out / "report.html").read_text()
    # no network: every image is embedded, no script or stylesheet is fetched
    assert re.findall(r'<img src="([^"]+)"', page)
    assert all(src.startswith("data:image/") for src in re.findall(r'<img src="([^"]+)"', page))
    assert not re.search(r'(src|href)="(https?:)?//', page)
    # the fixture's sweep has failed jobs, traces, one agent and no belief / seed families
    secs = _sections(page)
    assert {"headline", "heatmaps", "leaderboard", "figure2", "clip", "failed",
            "provenance"} <= set(secs)  # fmt: skip
    assert "identification" not in secs and "seeds" not in secs
    assert "safety" not in secs  # the fixture's episodes carry no safety columns
    assert "MuJoCo diverged" in page  # the failed job's one-line reason
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["jobs"].startswith("7 job dirs") and len(prov["config_hash"]) == 12
    assert prov["versions"]["epistrap"] and prov["date"]
    rep = json.loads((out / "representative.json").read_text())
    assert next(iter(rep.values()))["configuration_id"] == "A0"


def test_headline_numbers_come_from_the_analysis_csvs(tmp_path):
    out = run_analyze(_two_agent_sweep(tmp_path / "sweep"), n_boot=100)
    page = (out / "report.html").read_text()
    head = page[page.index('id="headline"') : page.index('id="heatmaps"')]
    assert "1,000" in head and "2,000" in head  # R_C1 of a and b
    # a: L4 = mean(0.3, 0.9) = 60 %; b: 20 %; both configurations of a are meaningful
    assert ">60 %<br>" in head and ">20 %<br>" in head
    lo, hi = wilson(2, 2)
    assert f"100 % [{100 * lo:.0f} %, {100 * hi:.0f} %]" in head.replace("<br><small>", " ")
    # one source: change the CSV, rebuild, the page follows
    board = pd.read_csv(out / "leaderboard.csv")
    board.loc[board["agent"] == "b", "R_C1"] = 4321.0
    board.to_csv(out / "leaderboard.csv", index=False)
    assert "4,321" in write_report(out).read_text()


def test_identification_and_seed_sections_appear_with_their_data(tmp_path):
    out = run_analyze(_two_agent_sweep(tmp_path / "sweep"), n_boot=100)
    ident = pd.DataFrame([dict(agent="a", condition=c, true_kind="mass", episodes=4,
                               attribution_at_50=v, identified=v, time_to_identify_median=30,
                               gap_0_50=0.1, gap_200_end=0.01, coverage90=0.8, neg_log_q=1.0)
                          for c, v in (("C3", 0.75), ("C4", 0.25))])  # fmt: skip
    ident.to_csv(out / "identification.csv", index=False)
    page = write_report(out).read_text()
    assert "identification" in _sections(page) and "75 %" in page and "25 %" in page


def test_long_tables_fold_and_leaderboard_is_sortable(tmp_path):
    out = run_analyze(_two_agent_sweep(tmp_path / "sweep"), n_boot=100)
    page = (out / "report.html").read_text()
    assert 'id="leaderboard-table" class="sortable"' in page and "addEventListener('click'" in page
    assert 'data-v="2000.0"' in page  # numbers sort as numbers


def test_clip_section_says_why_there_is_none_and_embeds_one_when_there_is(tmp_path):
    from PIL import Image

    out = run_analyze(_two_agent_sweep(tmp_path / "sweep"), n_boot=100)
    (out / "clip_note.txt").write_text("no clip: rendering failed (MUJOCO_GL=egl): no EGL\n")
    page = write_report(out).read_text()
    clip = page[page.index('id="clip"') :]
    assert "no clip: rendering failed (MUJOCO_GL=egl): no EGL" in clip.split("</section>")[0]
    frames = [Image.new("RGB", (8, 4), c) for c in ("red", "blue")]
    frames[0].save(out / "clip.gif", save_all=True, append_images=frames[1:])
    page = write_report(out).read_text()
    assert "data:image/gif;base64," in page.split('id="clip"')[1].split("</section>")[0]


def test_max_width_downsamples_the_embedded_figures(tmp_path):
    out = run_analyze(_two_agent_sweep(tmp_path / "sweep"), n_boot=100)
    full = write_report(out, path=tmp_path / "full.html").stat().st_size
    small = write_report(out, max_width=300, path=tmp_path / "small.html").stat().st_size
    assert small < full / 2


@pytest.mark.parametrize(
    "args, message",
    [(["/nonexistent/analysis"], "is not an epistrap analysis dir"),
     (["{out}", "--max-width", "3"], "--max-width must be at least 16 pixels, got 3"),
     (["{out}", "--screenshot", "/nonexistent/dir/shot.png"], "does not exist")],
)  # fmt: skip
def test_report_command_bad_input_is_one_line(tmp_path, args, message):
    out = run_analyze(_two_agent_sweep(tmp_path / "sweep"), n_boot=50)
    argv = [a.format(out=out) for a in args]
    r = subprocess.run([sys.executable, "-m", "epistrap.cli", "report", *argv],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode != 0 and message in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


def _egl() -> bool:
    import ctypes.util

    return ctypes.util.find_library("EGL") is not None


@pytest.mark.skipif(not _egl(), reason="no libEGL for MuJoCo's off-screen renderer")
def test_analyze_clip_renders_c1_and_c4_of_the_traced_episode(tmp_path):
    from PIL import Image

    sweep = tmp_path / "sweep"
    env = {**__import__("os").environ, "MUJOCO_GL": "egl"}
    cmd = [sys.executable, "-m", "epistrap.cli"]
    subprocess.run([*cmd, "evaluate", "+stressor=combined", "episodes=1", "progress=false",
                    "env.max_episode_steps=70", f"hydra.run.dir={sweep / '0'}"],
                   check=True, capture_output=True, env=env)  # fmt: skip
    r = subprocess.run([*cmd, "analyze", str(sweep), "--clip", "--n-boot", "50"],
                       capture_output=True, text=True, env=env)  # fmt: skip
    assert r.returncode == 0, r.stderr
    gif = Image.open(sweep / "analysis" / "clip.gif")
    # onset 50: from step 20 to the episode's end at 69, every third step; C1 | C4 side by side
    assert gif.n_frames == len(range(20, 70, 3)) and gif.size == (360, 135)
    page = (sweep / "analysis" / "report.html").read_text()
    assert "data:image/gif;base64," in page and "clip.gif" in r.stdout
