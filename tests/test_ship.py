"""`epistrap ship` (epistrap/ship.py): the selection rule of
benchmarks/results/robust_single_select/RULE.md, what a shipped folder holds, atomic replacement,
one-line bad input. Ships into a temp assets dir only (``epistrap.paths.assets_dir`` patched);
scores are patched in except for one tiny end-to-end ship (1 episode, 60 steps)."""

from __future__ import annotations

import gzip
import importlib.util
import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

import epistrap.ship as ship_mod
from epistrap import paths
from epistrap.cli import main as cli
from epistrap.policy.checkpoint import load_checkpoint, save_checkpoint

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "epistrap" / "assets" / "walker2d_lstm_ppo"  # a real walker2d checkpoint, seed 1
FRAMES = (1000, 2000, 3000)
TINY = [
    "--episodes", "1", "--max-episode-steps", "60", "--no-progress",
    "--override", "stressor.onset=20", "--override", "kappa.t_pre=30",
    "--override", "kappa.epochs=20", "--override", "episodes=1",
]  # fmt: skip


@pytest.fixture
def assets(tmp_path, monkeypatch):
    d = tmp_path / "assets"
    d.mkdir()
    monkeypatch.setattr(paths, "assets_dir", lambda: d)
    return d


def _save(path: Path, state: dict, **changes) -> Path:
    state = {k: v for k, v in state.items() if k != "format"}
    return save_checkpoint(path, **{**state, **changes})


@pytest.fixture(scope="module")
def source_state():
    return load_checkpoint(SOURCE / "checkpoint.pt")


@pytest.fixture
def run(tmp_path, source_state):
    """A run dir as `epistrap train agent.keep_checkpoints=true` leaves it: three kept
    checkpoints, checkpoint.pt = a copy of the last, logs past every checkpoint."""
    r = tmp_path / "run"
    (r / ".hydra").mkdir(parents=True)
    for f in FRAMES:
        _save(r / "checkpoints" / f"frames_{f:08d}.pt", source_state, frames=f)
    shutil.copyfile(r / "checkpoints" / "frames_00003000.pt", r / "checkpoint.pt")
    for f in ("config.yaml", "overrides.yaml"):
        shutil.copyfile(SOURCE / ".hydra" / f, r / ".hydra" / f)
    log = pd.DataFrame(
        {
            "frames": [500, 1000, 1500, 2000, 2500, 3000],
            "episodes": [2, 0, 3, 1, 4, 2],
            "episode_return_mean": [10.0, 99.0, 30.0, 40.0, 50.0, 60.0],
        }
    )
    log.to_csv(r / "train_log.csv", index=False)
    eps = pd.DataFrame({"frames": [600, 1000, 1900, 2100, 3000], "return": [1, 2, 3, 4, 5]})
    eps.to_csv(r / "train_episodes.csv", index=False)
    summary = {"status": "ok", "env": "walker2d", "seed": 1, "frames": 3000}
    (r / "summary.json").write_text(json.dumps(summary))
    return r


def fake_scores(monkeypatch, table: dict):
    """score_checkpoint -> the row of ``table[frames] = (R_C1, R_C2, R_C3)``; records calls."""
    calls = []

    def score(path, seed=1000, episodes=10, overrides=()):
        frames = int(load_checkpoint(path)["frames"])
        calls.append((Path(path).name, seed, episodes))
        r1, r2, r3 = table[frames]
        return {
            "checkpoint": str(path), "frames": frames, "R_C1": r1, "R_C2": r2, "R_C3": r3,
            "loss_C2": 1 - r2 / r1, "loss_C3": 1 - r3 / r1,
            "fell_C1": 0.0, "fell_C2": 0.0, "fell_C3": 0.0, "score": min(r2, r3),
        }  # fmt: skip

    monkeypatch.setattr(ship_mod, "score_checkpoint", score)
    return calls


def fake_calibration(monkeypatch):
    def calibrate_into(dest, final, overrides=()):
        (dest / "regime").mkdir(exist_ok=True)
        (dest / "regime" / "calibrated.yaml").write_text("name: passive\ntau_low: 0.1\n")
        (dest / "calibration.csv").write_text("condition\nC1\n")
        out = {"tau_low": 0.1, "tau_high": 0.5, "checkpoint": str(final / "checkpoint.pt")}
        (dest / "calibration.json").write_text(json.dumps(out))
        return out

    monkeypatch.setattr(ship_mod, "calibrate_into", calibrate_into)


def run_cli(capsys, *argv) -> tuple[int, str, str]:
    try:
        cli(["ship", *map(str, argv)])
        code = 0
    except SystemExit as e:
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err


def leftovers(assets: Path) -> list[str]:
    return sorted(p.name for p in assets.iterdir() if p.name.startswith("."))


# ---------------------------------------------------------------------------- the rule
def test_choose_takes_the_best_worse_half_among_those_over_the_c1_bar():
    table = pd.DataFrame(
        {
            "checkpoint": ["a", "b", "c", "d", "e"],
            "frames": [5, 1, 2, 3, 4],
            "R_C1": [2999.0, 3000.0, 4000.0, 3500.0, 3200.0],
            "R_C2": [9000.0, 2000.0, 2600.0, 2500.0, 2600.0],
            "R_C3": [9000.0, 2400.0, 2500.0, 2700.0, 2500.0],
        }
    )
    table["score"] = table[["R_C2", "R_C3"]].min(axis=1)
    out, row = ship_mod.choose(table, 3000)
    # a's score 9000 is the highest but R_C1 < 3000; c and e tie at 2500: c has fewer frames
    assert row.checkpoint == "c" and out.chosen.sum() == 1
    assert out.eligible.tolist() == [False, True, True, True, True]
    assert out.loc[out.chosen, "checkpoint"].tolist() == ["c"]
    same_frames = table.assign(frames=7)
    assert ship_mod.choose(same_frames, 3000)[1].checkpoint == "c"  # then the first listed
    with pytest.raises(ship_mod.EpistrapError) as e:
        ship_mod.choose(table, 5000)
    assert "best R_C1 4000 at frames 2" in str(e.value) and "\n" not in str(e.value)


def test_select_ships_the_rules_pick_with_its_table_and_cut_logs(run, assets, monkeypatch, capsys):
    # frames 3000 has the best score but misses the bar; 1000 and 2000 tie -> 1000 (fewer frames)
    calls = fake_scores(
        monkeypatch, {1000: (3100, 2500, 2600), 2000: (3300, 2700, 2500), 3000: (2900, 4000, 4000)}
    )
    fake_calibration(monkeypatch)
    code, out, err = run_cli(capsys, run, "nominal", "--select", "--no-progress")
    assert code == 0, err
    # checkpoint.pt is a byte copy of frames_00003000.pt: scored once
    assert sorted(c[0] for c in calls) == [f"frames_{f:08d}.pt" for f in FRAMES]
    assert {(c[1], c[2]) for c in calls} == {(1000, 10)}  # the rule's seed and episodes
    dest = assets / "walker2d_lstm_ppo"
    sel = pd.read_csv(dest / "selection.csv")
    assert sel.frames.tolist() == list(FRAMES)
    assert sel.eligible.tolist() == [True, True, False]
    assert sel.chosen.tolist() == [True, False, False]
    for col in ("checkpoint", "R_C1", "R_C2", "R_C3", "loss_C2", "loss_C3", "fell_C1", "score"):
        assert col in sel.columns
    assert (dest / "checkpoint.pt").read_bytes() == (
        run / "checkpoints" / "frames_00001000.pt"
    ).read_bytes()
    assert paths.resolve_checkpoint("nominal") == (dest / "checkpoint.pt", "nominal")
    log = pd.read_csv(dest / "train_log.csv")
    assert log.frames.tolist() == [500, 1000]
    with gzip.open(dest / "train_episodes.csv.gz", "rt") as f:
        assert pd.read_csv(f).frames.tolist() == [600, 1000]
    s = json.loads((dest / "summary.json").read_text())
    assert s["frames"] == s["selected_checkpoint_frames"] == 1000 and s["run_frames"] == 3000
    assert s["final_return_mean_last10"] == 10.0  # the 1000-frame row had no episodes
    assert s["checkpoint"] == str(dest / "checkpoint.pt") and s["seed"] == 1
    assert s["selection"]["min_r_c1"] == 3000 and s["selection"]["candidates"] == 3
    assert (dest / ".hydra" / "config.yaml").is_file() and (
        dest / "regime/calibrated.yaml"
    ).is_file()
    assert "frames_00001000.pt" in out and leftovers(assets) == []


def test_without_select_the_runs_last_checkpoint_ships_unscored(run, assets, monkeypatch, capsys):
    calls = fake_scores(monkeypatch, {})
    fake_calibration(monkeypatch)
    code, _, err = run_cli(capsys, run, "robust_single@1")
    assert code == 0, err
    assert calls == []
    dest = assets / "walker2d_robust_single_s1"  # no default folder yet: seed 1 is an extra one
    assert paths.resolve_checkpoint("robust_single@1") == (
        dest / "checkpoint.pt",
        "robust_single@1",
    )
    assert paths.family_seeds("robust_single") == [1]
    assert not (dest / "selection.csv").exists()
    assert load_checkpoint(dest / "checkpoint.pt")["frames"] == 3000
    assert pd.read_csv(dest / "train_log.csv").frames.max() == 3000


def test_selected_ships_a_study_selects_pick_with_its_table_and_rule(
    run, assets, monkeypatch, capsys, tmp_path
):
    calls = fake_scores(monkeypatch, {})
    fake_calibration(monkeypatch)
    chosen = tmp_path / "select"
    chosen.mkdir()
    pick = run / "checkpoints" / "frames_00002000.pt"
    table = pd.DataFrame({"checkpoint": [str(pick)], "frames": [2000], "R_C1": [2600.0],
                          "score": [2100.0], "eligible": [True], "chosen": [True]})  # fmt: skip
    table.to_csv(chosen / "selection.csv", index=False)
    record = {"checkpoint": str(pick), "rule": "halves", "min_r_c1": 2500.0, "frames": 2000}
    (chosen / "selected.json").write_text(json.dumps(record))
    code, _, err = run_cli(capsys, run, "robust_single@1", "--selected", chosen)
    assert code == 0, err
    assert calls == []  # the study scored it; ship does not again
    dest = assets / "walker2d_robust_single_s1"
    assert load_checkpoint(dest / "checkpoint.pt")["frames"] == 2000
    assert pd.read_csv(dest / "selection.csv").R_C1.tolist() == [2600.0]
    record = json.loads((dest / "summary.json").read_text())["selection"]
    assert record["rule"] == "halves" and record["min_r_c1"] == 2500.0
    assert record["candidates"] == 1 and record["selected"] == str(chosen.resolve())
    assert pd.read_csv(dest / "train_log.csv").frames.max() == 2000


def test_explicit_candidates_and_dry_run_write_nothing(run, assets, monkeypatch, capsys):
    fake_scores(monkeypatch, {1000: (3100, 2500, 2600), 2000: (3300, 2700, 2800)})
    fake_calibration(monkeypatch)
    ckpts = [run / "checkpoints" / f"frames_{f:08d}.pt" for f in (1000, 2000)]
    code, out, err = run_cli(capsys, run, "nominal", "--candidates", *ckpts, "--dry-run")
    assert code == 0, err
    assert "would ship" in out and "frames_00002000.pt (frames 2000)" in out
    assert list(assets.iterdir()) == []


def test_a_ship_replaces_an_existing_folder_only_when_complete(run, assets, monkeypatch, capsys):
    fake_calibration(monkeypatch)
    dest = assets / "walker2d_lstm_ppo"
    dest.mkdir()
    (dest / "old_marker").write_text("old")
    code, _, err = run_cli(capsys, run, "nominal")
    assert code == 0, err
    assert not (dest / "old_marker").exists() and (dest / "checkpoint.pt").is_file()
    assert leftovers(assets) == []


@pytest.mark.parametrize("exc", [RuntimeError("boom"), KeyboardInterrupt()])
def test_an_interrupted_ship_leaves_the_old_folder_and_no_temp_dir(
    run, assets, monkeypatch, capsys, exc
):
    def calibrate_into(dest, final, overrides=()):
        assert (dest / "checkpoint.pt").is_file() and (dest / "summary.json").is_file()
        raise exc

    monkeypatch.setattr(ship_mod, "calibrate_into", calibrate_into)
    dest = assets / "walker2d_lstm_ppo"
    dest.mkdir()
    (dest / "checkpoint.pt").write_bytes(b"old")
    with pytest.raises(type(exc)):
        ship_mod.ship(run, "nominal", echo=lambda s: None)
    assert (dest / "checkpoint.pt").read_bytes() == b"old" and sorted(os_names(dest)) == [
        "checkpoint.pt"
    ]
    assert leftovers(assets) == []


def test_a_failed_rename_puts_the_old_folder_back(run, assets, monkeypatch):
    fake_calibration(monkeypatch)
    dest = assets / "walker2d_lstm_ppo"
    dest.mkdir()
    (dest / "checkpoint.pt").write_bytes(b"old")
    real = ship_mod.os.replace

    def replace(src, dst):
        if ".ship-" in str(src):
            raise OSError("disk gone")
        return real(src, dst)

    monkeypatch.setattr(ship_mod.os, "replace", replace)
    with pytest.raises(OSError, match="disk gone"):
        ship_mod.ship(run, "nominal", echo=lambda s: None)
    assert (dest / "checkpoint.pt").read_bytes() == b"old" and leftovers(assets) == []


def os_names(d: Path) -> list[str]:
    return [p.name for p in d.iterdir()]


# ------------------------------------------------------------------------ bad input
def _foreign(run: Path, state: dict, **changes) -> Path:
    return _save(run / "checkpoint.pt", state, **changes)


@pytest.mark.parametrize(
    "case, needle",
    [
        ("missing_run", "does not exist"),
        ("no_checkpoint", "no checkpoint in"),
        ("no_kept_checkpoints", "neither checkpoint.pt nor checkpoints/frames_*.pt"),
        ("unknown_name", "valid: nominal, robust_single, robust_joint, adaptive"),
        ("other_env", "was trained on Hopper-v5"),
        ("other_obs", "has obs dim 11"),
        ("no_summary", "lacks summary.json"),
        ("bad_log", "train_log.csv has no frames column"),
        ("two_seeds", "name two different seeds"),
        ("wrong_seed", "trained with seed 1, not 2"),
        ("default_seed", "shipped default seed is 0"),
        ("bar", "no candidate reaches validation R_C1 >= 3000"),
        ("missing_candidate", "no such checkpoint"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_nothing_written(
    run, assets, monkeypatch, capsys, source_state, case, needle
):
    fake_scores(monkeypatch, {f: (2500, 2000, 2000) for f in FRAMES})
    fake_calibration(monkeypatch)
    name, extra = "nominal", []
    if case == "missing_run":
        run = run.parent / "nope"
    elif case == "no_checkpoint":
        (run / "checkpoint.pt").unlink()
    elif case == "no_kept_checkpoints":
        (run / "checkpoint.pt").unlink()
        shutil.rmtree(run / "checkpoints")
        extra = ["--select"]
    elif case == "unknown_name":
        name = "robust_singel"
    elif case == "other_env":
        cfg = {
            **source_state["config"],
            "env": {**source_state["config"]["env"], "gym_id": "Hopper-v5"},
        }
        _foreign(run, source_state, config=cfg)
    elif case == "other_obs":
        _foreign(run, source_state, obs_dim=11)
    elif case == "no_summary":
        (run / "summary.json").unlink()
    elif case == "bad_log":
        (run / "train_log.csv").write_text("step,return\n1,2\n")
    elif case == "two_seeds":
        name, extra = "nominal@1", ["--seed-of-family", "2"]
    elif case == "wrong_seed":
        name = "nominal@2"
    elif case == "default_seed":
        d = assets / "walker2d_lstm_ppo"
        d.mkdir()
        (d / "summary.json").write_text(json.dumps({"seed": 0}))
        (d / "checkpoint.pt").write_bytes(b"old")
    elif case == "bar":
        extra = ["--select"]
    elif case == "missing_candidate":
        extra = ["--candidates", run / "nope.pt"]
    before = sorted(str(p) for p in assets.rglob("*"))
    code, _, err = run_cli(capsys, run, name, *extra, "--no-progress")
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1, err
    assert lines[0].startswith("epistrap: error:") and needle in lines[0], err
    if case == "bar":
        assert "best R_C1 2500" in lines[0]
    assert sorted(str(p) for p in assets.rglob("*")) == before


@pytest.mark.parametrize(
    "text, extra, needle",
    [(None, [], "no selected.json there"), ("{not json", [], "unreadable selected.json"),
     ('{"rule": "halves"}', [], "unreadable selected.json"),
     ("{}", ["--select"], "does not go with --select")],
)  # fmt: skip
def test_a_bad_selected_dir_is_one_line_exit_2(run, assets, capsys, text, extra, needle):
    sel = run.parent / "sel"
    sel.mkdir()
    if text is not None:
        (sel / "selected.json").write_text(text)
    code, _, err = run_cli(capsys, run, "nominal", "--selected", sel, *extra)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and needle in lines[0], err
    assert list(assets.iterdir()) == []


# ------------------------------------------------------------------- end to end, tiny
def test_a_tiny_real_ship_scores_calibrates_and_resolves_by_name(run, assets, capsys):
    from hydra import compose, initialize_config_dir

    code, out, err = run_cli(capsys, run, "nominal", "--select", "--min-r-c1", "0", *TINY)
    assert code == 0, err
    dest = assets / "walker2d_lstm_ppo"
    path, aid = paths.resolve_checkpoint("nominal")
    assert (path, aid) == (dest / "checkpoint.pt", "nominal")
    sel = pd.read_csv(dest / "selection.csv")
    assert len(sel) == 3 and sel.chosen.sum() == 1 and sel.R_C1.notna().all()
    # the three candidates are one policy: equal scores, so the fewest frames wins
    assert sel.frames[sel.chosen].item() == 1000
    cal = json.loads((dest / "calibration.json").read_text())
    assert cal["checkpoint"] == str(dest / "checkpoint.pt") and cal["tau_low"] < cal["tau_high"]
    assert str(dest) in (dest / "regime" / "calibrated.yaml").read_text()
    assert (dest / "calibration.csv").is_file() and not (dest / "calibrate_run").exists()
    s = json.loads((dest / "summary.json").read_text())
    assert "env.max_episode_steps=60" in s["ship_overrides"]
    from epistrap.paths import conf_dir

    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        back = compose(
            config_name="evaluate",
            overrides=["regime=calibrated", f"hydra.searchpath=[file://{dest}]"],
        )
    assert back.regime.tau_low == pytest.approx(cal["tau_low"])
    assert leftovers(assets) == []


def test_select_checkpoint_script_keeps_its_cli_and_csv(run, tmp_path, monkeypatch, capsys):
    fake_scores(monkeypatch, {1000: (3100, 2500, 2600), 2000: (3300, 2700, 2500)})
    spec = importlib.util.spec_from_file_location(
        "select_checkpoint", ROOT / "benchmarks" / "select_checkpoint.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path / "sel" / "selection.csv"
    ckpts = [str(run / "checkpoints" / f"frames_{f:08d}.pt") for f in (2000, 1000)]
    assert mod.main([*ckpts, "--out", str(out)]) == 0
    df = pd.read_csv(out)
    assert df.columns.tolist() == ship_mod.SCORE_COLUMNS and df.frames.tolist() == [1000, 2000]
    assert "best (max min(R_C2, R_C3) on seed 1000)" in capsys.readouterr().out
    assert mod.main([str(run / "nope.pt"), "--out", str(out)]) == 2


def test_average_checkpoints_means_the_weights_and_keeps_the_last_normaliser(tmp_path):
    import torch

    from epistrap.paths import reference_checkpoint
    from epistrap.policy.checkpoint import average_checkpoints, load_checkpoint, save_checkpoint
    from epistrap.ship import write_average
    from epistrap.utils import EpistrapError

    base = load_checkpoint(reference_checkpoint("robust_single"))
    base.pop("format")
    (tmp_path / "checkpoints").mkdir()
    for frames, shift in ((300, 3.0), (100, 1.0), (200, 2.0)):  # written out of order
        st = {**base, "frames": frames}
        st["actor"] = {k: (v + shift if k.endswith("weight_hh_l0") else v.clone())
                       for k, v in base["actor"].items()}  # fmt: skip
        st["actor"]["module.0.module.0.module.mean"] = torch.full_like(
            base["actor"]["module.0.module.0.module.mean"], float(frames)
        )
        save_checkpoint(tmp_path / "checkpoints" / f"frames_{frames:08d}.pt", **st)
    kept = sorted((tmp_path / "checkpoints").glob("frames_*.pt"))
    avg = average_checkpoints(kept[-2:])  # frames 200 and 300
    key = "module.0.module.1.lstm.weight_hh_l0"
    torch.testing.assert_close(avg["actor"][key], base["actor"][key] + 2.5)
    assert (avg["actor"]["module.0.module.0.module.mean"] == 300.0).all()  # the last's statistics
    assert avg["frames"] == 300 and avg["averaged_from"] == [200, 300]
    path = write_average(tmp_path, 3)
    assert path.name == "average_last3_00000300.pt"
    torch.testing.assert_close(load_checkpoint(path)["actor"][key], base["actor"][key] + 2.0)
    with pytest.raises(EpistrapError, match="--average-last 4"):
        write_average(tmp_path, 4)
