"""`epistrap multirun` / `epistrap analyze` end to end on tiny grids with the real evaluate:
joblib sweep completes and a rerun skips complete jobs, an injected failing job leaves the
others' results and is listed by analyze, submitit_local runs, bad input fails in one line."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_dir
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import open_dict

from epistrap import sweep
from epistrap.config import register_configs
from epistrap.envs import describe_half
from epistrap.paths import conf_dir
from epistrap.sweep import task as commands
from epistrap.utils import EpistrapError

warnings.filterwarnings("ignore")
register_configs()
REPO = Path(__file__).resolve().parents[1]
TRAIN_TINY = [
    "agent.num_envs=2",
    "agent.rollout_len=32",
    "agent.seq_len=16",
    "agent.num_minibatches=2",
    "agent.epochs=1",
    "agent.total_frames=64",
    "progress=false",
]
EVAL_TINY = [
    "episodes=2",
    "trace_episodes=1",
    "env.max_episode_steps=80",
    "stressor.onset=20",
    "kappa.t_pre=30",
    "kappa.epochs=20",
]


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory):
    from epistrap.train import train

    out = tmp_path_factory.mktemp("ckpt")
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        cfg = compose(config_name="train", overrides=TRAIN_TINY)
    train(cfg, out)
    return out / "checkpoint.pt"


def cli(*args, cwd):
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    env.pop(sweep.TOTAL_ENV, None)
    return subprocess.run(
        [sys.executable, "-m", "epistrap.cli", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def summaries(sweep_dir):
    jobs = sorted(
        (p for p in sweep_dir.iterdir() if (p / ".hydra").is_dir()), key=lambda p: int(p.name)
    )
    return [json.loads((j / "summary.json").read_text()) for j in jobs]


def one_error_line(stderr):
    lines = [ln for ln in stderr.strip().splitlines() if ln.strip()]
    assert lines and lines[-1].startswith("epistrap: error: "), stderr
    return lines[-1]


# ------------------------------------------------------------------ config groups / plan


@pytest.mark.parametrize(
    "group,option,expected",
    [
        ("observation", "mask1", "mask:1"),
        ("observation", "mask2", "mask:2"),
        ("observation", "mask3", "mask:3"),
        ("observation", "mask4", "mask:4"),
        ("observation", "mask6", "mask:6"),
        ("observation", "noise0_1", "noise:0.1"),
        ("dynamics", "delay1", "action_delay:1"),
        ("dynamics", "delay2", "action_delay:2"),
        ("dynamics", "delay3", "action_delay:3"),
        ("dynamics", "mass1_5", "mass:1.5"),
        ("dynamics", "mass2_0", "mass:2"),
        ("dynamics", "gear0_6", "gear:0.6"),
        ("dynamics", "friction0_5", "friction:0.5"),
    ],
)
def test_half_groups_patch_the_stressor(group, option, expected):
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        cfg = compose("evaluate", ["+stressor=combined", f"+{group}={option}"])
    st = cfg.stressor
    assert describe_half(st[group], cfg.env) == expected
    other = "dynamics" if group == "observation" else "observation"
    assert (
        describe_half(st[other], cfg.env)
        == {"dynamics": "action_delay:1", "observation": "mask:1"}[other]
    )
    assert st.onset == 50 and st.name == "combined"


def test_plan_paper_grid_and_command_line_grid():
    p = sweep.plan([])
    assert p.sweep == "paper" and p.total == 120 and p.launcher == "batched"
    assert dict(p.axes) == {"+observation": 5, "+dynamics": 6, "seed": 4}
    assert "${" not in p.sweep_dir and p.sweep_dir.startswith("multirun/evaluate/paper/")
    assert p.args[0] == "--multirun" and p.args[-1] == f"hydra.sweep.dir={p.sweep_dir}"
    assert p.args[1] == "+stressor=combined"  # before the halves it is patched by
    # a command-line axis replaces the sweep's, whatever its + prefix
    p = sweep.plan(
        [
            "observation=mask1,mask2",
            "+dynamics=delay1",
            "seed=0,1",
            "episodes=5",
            "hydra.sweep.dir=/tmp/x",
            "hydra/launcher=submitit_local",
        ]
    )
    assert p.total == 4 and dict(p.axes) == {"+observation": 2, "seed": 2}
    assert "+observation=mask1,mask2" in p.args and "+dynamics=delay1" in p.args
    assert p.sweep_dir == "/tmp/x" and p.launcher == "submitit_local"
    assert sweep.plan(["sweep=tiny"]).total == 4


@pytest.mark.parametrize(
    "argv,msg",
    [
        (["sweep=nope"], "sweep='nope': unknown sweep"),
        (["+observation=mask1,mask9"], "observation='mask9': unknown observation"),
        (["episodes=abc"], "episodes=abc"),
        (["nokey=1"], "nokey"),
        (["episodez=2"], "episodez: no key 'episodez' at the top level; closest: episodes"),
        (["sweep=tiny", "agent_labl=x"], "closest: agent_label"),
    ],
)
def test_plan_bad_input_is_one_line(argv, msg):
    with pytest.raises(EpistrapError) as e:
        sweep.plan(argv)
    assert msg in str(e.value) and "\n" not in str(e.value)


# ------------------------------------------------------------- run_evaluate failure modes


@pytest.fixture(autouse=True)
def _no_hydra_config_left():
    yield
    HydraConfig.instance().cfg = None


def _hydra_cfg(tmp_path, mode, overrides=("+stressor=combined",)):
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        cfg = compose("evaluate", list(overrides), return_hydra_config=True)
    with open_dict(cfg):
        cfg.hydra.mode = mode
        cfg.hydra.sweep.dir = str(tmp_path)
        cfg.hydra.runtime.output_dir = str(tmp_path / "0")
    HydraConfig.instance().set_config(cfg)
    return cfg


@pytest.mark.parametrize("mode", [RunMode.MULTIRUN, RunMode.RUN])
def test_unexpected_error_becomes_failed_summary(tmp_path, monkeypatch, mode):
    import epistrap.evaluate

    def boom(cfg, run_dir):
        raise RuntimeError("kaboom\nsecond line")

    monkeypatch.setattr(epistrap.evaluate, "evaluate", boom)
    cfg = _hydra_cfg(tmp_path, mode)
    run_dir = tmp_path / "0"
    (run_dir / ".hydra").mkdir(parents=True)
    if mode == RunMode.MULTIRUN:
        out = commands.run_evaluate(cfg, run_dir)  # returns: the other jobs go on
        assert out["status"] == "failed"
    else:
        with pytest.raises(RuntimeError):
            commands.run_evaluate(cfg, run_dir)
    s = json.loads((run_dir / "summary.json").read_text())
    assert s["status"] == "failed" and s["error"] == "RuntimeError: kaboom"
    assert s["configuration_id"] == "walker2d|mask:1|action_delay:1|seed0"
    assert (
        s["overrides"] == ["+stressor=combined"] and "kaboom" in (run_dir / "error.txt").read_text()
    )


def test_single_run_epistrap_error_propagates_and_writes_nothing(tmp_path):
    cfg = _hydra_cfg(tmp_path, RunMode.RUN, ["+stressor=combined", "checkpoint=/nonexistent"])
    with pytest.raises(EpistrapError, match="checkpoint '/nonexistent' does not exist"):
        commands.run_evaluate(cfg, tmp_path / "0")
    assert not (tmp_path / "0" / "summary.json").exists()


def test_complete_only_with_same_overrides(tmp_path):
    (tmp_path / "episodes.csv").write_text("x\n")
    (tmp_path / "summary.json").write_text(
        json.dumps({"status": "ok", "overrides": ["seed=0", "progress=false"]})
    )
    assert sweep.is_complete(
        tmp_path, ["seed=0", "progress=true"]
    )  # progress does not change results
    assert not sweep.is_complete(tmp_path, ["seed=1"])
    (tmp_path / "summary.json").write_text(
        json.dumps({"status": "failed", "overrides": ["seed=0"]})
    )
    assert not sweep.is_complete(tmp_path, ["seed=0"])


# ------------------------------------------------------------------------- end to end


def test_tiny_joblib_sweep_completes_then_rerun_skips(tmp_path, ckpt):
    sd = tmp_path / "sweep"
    args = [
        "multirun",
        "sweep=tiny",
        *EVAL_TINY,
        f"checkpoint={ckpt}",
        f"hydra.sweep.dir={sd}",
        "hydra.launcher.n_jobs=2",
    ]
    r = cli(*args, cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    got = summaries(sd)
    assert len(got) == 4 and all(s["status"] == "ok" for s in got)
    assert {(s["observation_stressor"], s["dynamics_stressor"]) for s in got} == {
        ("mask:1", "action_delay:1"),
        ("mask:1", "mass:1.5"),
        ("mask:2", "action_delay:1"),
        ("mask:2", "mass:1.5"),
    }
    assert all((sd / str(i) / f).is_file() for i in range(4) for f in ("episodes.csv", "trace.csv"))
    assert "[4/4 done]" in r.stdout and "4 complete (4 ran now, 0 skipped" in r.stdout
    assert "env steps:" not in r.stdout  # nothing shared: no line about it
    assert f"epistrap analyze {sd}" in r.stdout
    assert not (tmp_path / "multirun").exists()  # hydra.sweep.dir honoured
    # the sweep analysed itself: no second command
    out = sd / "analysis"
    effects = pd.read_csv(out / "interaction_effects.csv")
    assert len(effects) == 4 and (out / "summary.md").is_file()
    assert all((out / f).is_file() for f in ("synergy_heatmap.png", "figure2_replica.png"))
    assert f"-> {out}/summary.md" in r.stdout

    files = [
        sd / str(i) / f for i in range(4) for f in ("summary.json", "episodes.csv", "trace.csv")
    ]
    mtimes = [f.stat().st_mtime_ns for f in files]
    r = cli(*args, cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.count("skip (complete)") == 4 and "0 ran now, 4 skipped" in r.stdout
    assert [f.stat().st_mtime_ns for f in files] == mtimes


def test_batched_launcher_writes_what_one_hydra_job_per_configuration_writes(tmp_path, ckpt):
    """The default launcher (one worker, the 4 jobs in one lockstep chunk) against joblib (one
    Hydra job each): the same job dirs, .hydra/overrides.yaml and files (numbers within a
    tolerance: rows share the policy's matmuls, batch-invariant only where the CPU is)."""
    # 40 steps: where a CPU's matmuls are not batch-invariant, a last-bit difference has too
    # few steps of this chaotic walker to grow past the tolerance
    base = ["multirun", "sweep=tiny", *EVAL_TINY, "env.max_episode_steps=40", f"checkpoint={ckpt}"]
    one = cli(*base, f"hydra.sweep.dir={tmp_path / 'b'}", "hydra.launcher.n_jobs=1", cwd=tmp_path)
    two = cli(*base, f"hydra.sweep.dir={tmp_path / 'j'}", "hydra/launcher=joblib",
              "hydra.launcher.n_jobs=2", cwd=tmp_path)  # fmt: skip
    assert one.returncode == 0 and two.returncode == 0, one.stdout + one.stderr + two.stderr
    assert "launcher batched" in one.stdout and "[4/4 done]" in one.stdout
    timing = [json.loads((tmp_path / "b" / str(i) / "summary.json").read_text())["timing"]
              for i in range(4)]  # fmt: skip
    written, simulated = (sum(t[k] for t in timing) for k in ("env_steps", "simulated_steps"))
    assert simulated < written  # the chunk's jobs share their C1 episodes (share_rows)
    assert f"env steps: {simulated:,} simulated of {written:,} written" in one.stdout
    assert "env steps:" not in two.stdout  # one Hydra job each: nothing shared
    for i in range(4):
        b, j = tmp_path / "b" / str(i), tmp_path / "j" / str(i)
        assert (b / ".hydra" / "overrides.yaml").read_text() == (
            j / ".hydra" / "overrides.yaml"
        ).read_text()
        for name in ("episodes.csv", "trace.csv"):
            x, y = pd.read_csv(b / name), pd.read_csv(j / name)
            num = x.select_dtypes("number").columns
            assert x.shape == y.shape and x.drop(columns=num).equals(y.drop(columns=num))
            np.testing.assert_allclose(x[num].to_numpy(float), y[num].to_numpy(float),
                                       rtol=1e-4, atol=1e-5, equal_nan=True)  # fmt: skip
        sb, sj = (json.loads((d / "summary.json").read_text()) for d in (b, j))
        assert sb["status"] == sj["status"] == "ok" and sb["overrides"] == sj["overrides"]


def test_failing_job_keeps_the_others_and_analyze_lists_it(tmp_path, ckpt):
    sd = tmp_path / "sweep"
    args = [
        "multirun",
        "sweep=tiny",
        "+observation=mask1",
        "+dynamics=delay1",
        *EVAL_TINY,
        f"checkpoint={ckpt},/nonexistent/x.pt",
        f"hydra.sweep.dir={sd}",
    ]
    r = cli(*args, cwd=tmp_path)
    assert r.returncode == 1, r.stdout + r.stderr
    ok, bad = summaries(sd)
    assert ok["status"] == "ok" and (sd / "0" / "episodes.csv").is_file()
    assert (
        bad["status"] == "failed"
        and bad["error"] == "checkpoint '/nonexistent/x.pt' does not exist"
    )
    assert bad["configuration_id"] == "walker2d|mask:1|action_delay:1|seed0"
    assert "1 complete" in r.stdout and "1 failed" in r.stdout
    assert "checkpoint '/nonexistent/x.pt' does not exist" in r.stdout
    assert "1 of 2 job(s) failed" in one_error_line(r.stderr)

    # the partial sweep analysed what finished and lists what failed
    assert "1 job(s) failed or missing: analysed what finished" in r.stdout
    assert "/nonexistent/x.pt" in (sd / "analysis" / "failed_jobs.csv").read_text()
    a = cli("analyze", str(sd), "--n-boot", "50", cwd=tmp_path)
    assert a.returncode == 0, a.stdout + a.stderr
    out = sd / "analysis"
    assert f"summary: {out / 'summary.md'}" in a.stdout
    assert (
        "/nonexistent/x.pt" in a.stdout
        and "/nonexistent/x.pt" in (out / "failed_jobs.csv").read_text()
    )
    assert "/nonexistent/x.pt" in (out / "summary.md").read_text()
    assert (out / "interaction_effects.csv").is_file()

    # rerun: the complete job is skipped, only the failed one runs again
    mtime = (sd / "0" / "summary.json").stat().st_mtime_ns
    r = cli(*args, cwd=tmp_path)
    assert r.returncode == 1 and "0 ran now, 1 skipped" in r.stdout
    assert (sd / "0" / "summary.json").stat().st_mtime_ns == mtime


def test_submitit_local_launcher(tmp_path, ckpt):
    sd = tmp_path / "sweep"
    r = cli(
        "multirun",
        "sweep=tiny",
        "+observation=mask1",
        "+dynamics=delay1",
        *EVAL_TINY,
        f"checkpoint={ckpt}",
        f"hydra.sweep.dir={sd}",
        "hydra/launcher=submitit_local",
        "hydra.launcher.timeout_min=5",
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "launcher submitit_local" in r.stdout and "[1/1 done]" in r.stdout
    (s,) = summaries(sd)
    assert s["status"] == "ok" and (sd / ".submitit").is_dir()


def test_bad_input_one_line_nonzero(tmp_path):
    (tmp_path / "empty").mkdir()
    for args, msg in [
        (["analyze", str(tmp_path / "empty")], "no job dirs"),
        (["analyze", str(tmp_path / "missing")], "does not exist"),
        (["multirun", "sweep=nope", f"hydra.sweep.dir={tmp_path / 'sd'}"], "unknown sweep"),
        (
            ["multirun", "+dynamics=delay9", f"hydra.sweep.dir={tmp_path / 'sd'}"],
            "unknown dynamics",
        ),
    ]:
        r = cli(*args, cwd=tmp_path)
        assert r.returncode == 2 and msg in one_error_line(r.stderr), (args, r.stderr)
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "sd").exists() and not (tmp_path / "empty" / "analysis").exists()


def test_multirun_help(tmp_path):
    r = cli("multirun", "--help", cwd=tmp_path)
    assert r.returncode == 0
    for word in (
        "120",
        "joblib",
        "submitit_local",
        "submitit_slurm",
        "hydra.launcher.partition",
        "hydra.launcher.timeout_min",
        "hydra.sweep.dir=DIR",
        "skip",
        "epistrap analyze",
    ):
        assert word in r.stdout, word
    r = cli("analyze", "--help", cwd=tmp_path)
    assert r.returncode == 0 and "SWEEP_DIR" in r.stdout and "--n-boot" in r.stdout


def test_no_analyze_flag_and_a_job_held_by_another_process_is_skipped(tmp_path, ckpt):
    from epistrap.sweep.lock import JobLock

    sd = tmp_path / "sweep"
    args = ["multirun", "sweep=tiny", "+observation=mask1", "+dynamics=delay1", *EVAL_TINY,
            f"checkpoint={ckpt}", f"hydra.sweep.dir={sd}", "--no-analyze"]  # fmt: skip
    with JobLock(sd / "0") as held:  # as a second `epistrap multirun` running job 0 would
        assert held
        r = cli(*args, cwd=tmp_path)
        assert "skip (another process is running it)" in r.stdout, r.stdout + r.stderr
        assert r.returncode == 1 and not (sd / "0" / "summary.json").exists()
        with JobLock(sd / "0") as second:  # the lock is exclusive within one process too
            assert not second
    r = cli(*args, cwd=tmp_path)  # released: the job runs
    assert r.returncode == 0, r.stdout + r.stderr
    assert summaries(sd)[0]["status"] == "ok"
    assert not (sd / "analysis").exists()  # --no-analyze


def test_job_overrides_are_hydras_basic_sweeper_jobs_in_its_order():
    """plan() counts and orders jobs without Hydra's private BasicSweeper: same jobs, same
    order (checked against it here, where importing it is harmless)."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from epistrap.sweep.plan import job_overrides

    lines = ["+stressor=combined", "+observation=mask1,mask2,mask3", "+dynamics=delay1,gear0_6",
             "seed=0,1", "episodes=4"]  # fmt: skip
    overrides = OverridesParser.create().parse_overrides(lines)
    (hydra_jobs,) = BasicSweeper.split_arguments(overrides, None)
    assert job_overrides(overrides) == [list(j) for j in hydra_jobs] and len(hydra_jobs) == 12
