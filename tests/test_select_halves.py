"""The ``halves`` selection rule (epistrap/select_halves.py, #36): its validation configurations
cover every single half of the paper grid once, a checkpoint is scored by its worst half (the
halves' numbers are those a lone evaluation of the configuration gives), and a study's select
stage picks the best worst half among the checkpoints over the C1 bar."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import pandas as pd
import pytest
import yaml

import epistrap.select_halves as sh
from epistrap.study.select import select

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "epistrap" / "assets" / "walker2d_lstm_ppo" / "checkpoint.pt"
SHORT = ["env.max_episode_steps=60", "stressor.onset=20"]


def test_the_pairs_test_every_half_of_the_paper_grid_once():
    params = yaml.safe_load((ROOT / "conf" / "sweep" / "paper.yaml").read_text())
    params = params["hydra"]["sweeper"]["params"]
    masks, dynamics = params["+observation"].split(","), params["+dynamics"].split(",")
    assert {o for o, _ in sh.PAIRS} == set(masks)  # every mask in C2 (one twice)
    assert sorted(d for _, d in sh.PAIRS) == sorted(dynamics)  # every dynamics half once in C3


def test_a_checkpoint_is_scored_by_its_worst_half():
    from epistrap.evaluate import evaluate_frames
    from epistrap.ship import _compose

    pairs = sh.PAIRS[:2]  # mask1 + delay1, mask2 + delay2
    row = sh.score_halves(SOURCE, episodes=2, overrides=SHORT, pairs=pairs)
    halves = ["mask1", "delay1", "mask2", "delay2"]
    assert sorted(k[2:] for k in row if k.startswith("R_") and k != "R_C1") == sorted(halves)
    assert row["score"] == min(row[f"R_{h}"] for h in halves) == row[f"R_{row['worst_half']}"]
    assert all(0.0 <= row[f"fell_{h}"] <= 1.0 for h in [*halves, "C1"])
    cfg = _compose("evaluate", SOURCE, ["+stressor=combined", "+observation=mask2",
                                        "+dynamics=delay2", "conditions=[C1,C2,C3]", "kappa=none",
                                        "seed=1000", "episodes=2", "trace_episodes=0",
                                        "progress=false", *SHORT])  # fmt: skip
    with tempfile.TemporaryDirectory() as d:
        _, eps, _ = evaluate_frames(cfg, Path(d))
    alone = eps.groupby("condition")["return"].mean()
    # the lockstep rollout is not bit-exact against a lone one (batch rows), hence rel
    assert row["R_mask2"] == pytest.approx(alone["C2"], rel=1e-2)
    assert row["R_delay2"] == pytest.approx(alone["C3"], rel=1e-2)
    assert row["R_C1"] == pytest.approx(alone["C1"], rel=1e-2)  # C1: the same paired episodes


def test_the_study_select_stage_picks_the_best_worst_half(tmp_path, monkeypatch):
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    scores = {1000: (3500.0, 900.0), 2000: (2500.0, 2000.0), 3000: (3600.0, 1500.0)}
    for f in scores:
        (run / "checkpoints" / f"frames_{f:08d}.pt").write_bytes(str(f).encode())
    (run / "checkpoint.pt").write_bytes(b"3001")  # another file (frames 3001)

    def fake(path, seed, episodes, overrides, pairs):
        name = Path(path).name
        f = int(name[7:15]) if name.startswith("frames_") else 3001
        r_c1, worst = scores.get(f, (3600.0, 1500.0))
        row = {"checkpoint": str(path), "frames": f, "R_C1": r_c1, "fell_C1": 0.0}
        return {
            **row,
            "R_delay3": worst,
            "fell_delay3": 0.5,
            "worst_half": "delay3",
            "score": worst,
        }

    monkeypatch.setattr(sh, "score_halves", fake)
    chosen = select(run, tmp_path / "out", "halves")
    # 2000 has the best worst half but R_C1 under the 3,000 bar; 3000 ties 3001, fewer frames win
    assert chosen["frames"] == 3000 and chosen["rule"] == "halves"
    table = pd.read_csv(tmp_path / "out" / "selection.csv")
    assert table.frames.tolist() == [1000, 2000, 3000, 3001]
    assert table.chosen.tolist() == [False, False, True, False]
    assert table.eligible.tolist() == [True, False, True, True]
    assert "worst_half" in table.columns
    saved = json.loads((tmp_path / "out" / "selected.json").read_text())
    assert saved["checkpoint"].endswith("frames_00003000.pt") and saved["min_r_c1"] == 3000.0
    # a recipe's lower bar (min_r_c1) lets 2000's better worst half win
    lower = select(run, tmp_path / "low", "halves", 2400.0)
    assert lower["frames"] == 2000 and lower["min_r_c1"] == 2400.0
    assert pd.read_csv(tmp_path / "low" / "selection.csv").eligible.tolist() == [True] * 4


def test_a_run_with_no_eligible_checkpoint_keeps_its_scored_table(tmp_path, monkeypatch):
    from epistrap.utils import EpistrapError

    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    (run / "checkpoints" / "frames_00001000.pt").write_bytes(b"1000")
    (run / "checkpoint.pt").write_bytes(b"2000")

    def fake(path, seed, episodes, overrides, pairs):
        f = 1000 if Path(path).name.startswith("frames_") else 2000
        return {"checkpoint": str(path), "frames": f, "R_C1": 2800.0, "score": 100.0}

    monkeypatch.setattr(sh, "score_halves", fake)
    with pytest.raises(EpistrapError, match="no candidate reaches validation R_C1 >= 3000"):
        select(run, tmp_path / "out", "halves")
    kept = pd.read_csv(tmp_path / "out" / "selection.csv")  # minutes of scoring not lost
    assert kept.frames.tolist() == [1000, 2000] and kept.R_C1.tolist() == [2800.0, 2800.0]
    assert not (tmp_path / "out" / "selected.json").exists()


def test_the_final_checkpoint_copy_is_scored_once(tmp_path, monkeypatch):
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    for f in (1000, 2000):
        (run / "checkpoints" / f"frames_{f:08d}.pt").write_bytes(str(f).encode())
    (run / "checkpoint.pt").write_bytes(b"2000")  # train's copy of the last kept checkpoint
    scored = []

    def fake(path, seed, episodes, overrides, pairs):
        scored.append(Path(path).name)
        f = int(Path(path).name[7:15])
        return {"checkpoint": str(path), "frames": f, "R_C1": 3500.0, "score": float(f)}

    monkeypatch.setattr(sh, "score_halves", fake)
    assert select(run, tmp_path / "out", "halves")["frames"] == 2000
    assert scored == ["frames_00001000.pt", "frames_00002000.pt"]


def test_a_bar_that_is_not_a_number_is_a_one_line_error(tmp_path, capsys):
    from epistrap.study.select import main

    with pytest.raises(SystemExit) as e:
        main([str(tmp_path), str(tmp_path / "out"), "halves", "lots"])
    err = capsys.readouterr().err.strip().splitlines()
    assert e.value.code == 2 and err == ["epistrap: error: select: min_r_c1='lots' is not a number"]
    assert not (tmp_path / "out").exists()
