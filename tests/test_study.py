"""`epistrap study` (epistrap/study/, #37): the stage graph and its keys, a study that runs,
skips what is done and redoes only what changed, status after a failure, submitit's local
executor with a failing and a killed job, SIGTERM with no process left behind, two studies in
one directory, and one-line errors for a bad study file."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from epistrap.study import expand, load_study, status_table
from epistrap.study.commands import job_argv
from epistrap.utils import EpistrapError

TRAIN = ["agent.total_frames=512", "agent.num_envs=4", "agent.rollout_len=64"]
SWEEP = ["sweep=tiny", "+observation=mask1", "+dynamics=delay1", "episodes=1",
         "env.max_episode_steps=40", "kappa=none"]  # fmt: skip


def _study(tmp_path: Path, name="t", recipes=None, sweeps=None, **top) -> Path:
    recipes = recipes if recipes is not None else [{"name": "tiny", "overrides": TRAIN}]
    body = {"name": name, "dir": str(tmp_path / "out"), "recipes": recipes,
            "sweeps": sweeps if sweeps is not None else [], **top}  # fmt: skip
    path = tmp_path / f"{name}.yaml"
    path.write_text(json.dumps(body))  # JSON is YAML
    return path


def _cli(*args, timeout=600, **kw):
    return subprocess.run([sys.executable, "-m", "epistrap.cli", "study", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, **kw)  # fmt: skip


def _rows(path: Path, *overrides) -> dict[str, dict]:
    study = load_study(str(path), list(overrides))
    return {f"{r['stage']}/{r['job']}": r for r in status_table(expand(study, Path(study.dir)))}


def test_a_changed_override_changes_only_its_dependants_keys(tmp_path):
    path = _study(tmp_path, recipes=[{"name": "a", "overrides": TRAIN, "seeds": [0, 1]}],
                  shipped=["nominal"], sweeps=[{"name": "g", "overrides": SWEEP}])  # fmt: skip
    keys = {j.id: j.key for j in expand(load_study(str(path)), tmp_path)}
    assert list(keys) == ["sweep/g/nominal", "train/a_s0", "select/a_s0", "sweep/g/a@0",
                          "train/a_s1", "select/a_s1", "sweep/g/a@1", "analyse/g"]  # fmt: skip
    changed = {j.id: j.key for j in expand(load_study(str(path), ["recipes.0.seeds=[0,2]"]),
                                           tmp_path)}  # fmt: skip
    same = {k for k in keys if changed.get(k) == keys[k]}
    assert same == {"train/a_s0", "select/a_s0", "sweep/g/a@0", "sweep/g/nominal"}
    more = {j.id: j.key for j in expand(load_study(str(path), ["sweeps.0.overrides=[episodes=2]"]),
                                        tmp_path)}  # fmt: skip
    assert {k for k in keys if more[k] == keys[k]} == {"train/a_s0", "select/a_s0",
                                                       "train/a_s1", "select/a_s1"}  # fmt: skip


def test_a_recipes_r_c1_bar_keys_only_its_selects_and_reaches_the_command(tmp_path):
    recipe = {"name": "a", "overrides": TRAIN, "seeds": [0], "select": "halves"}
    path = _study(tmp_path, recipes=[recipe], sweeps=[{"name": "g", "overrides": SWEEP}])
    jobs = {j.id: j for j in expand(load_study(str(path)), tmp_path)}
    barred = {j.id: j for j in expand(load_study(str(path), ["recipes.0.min_r_c1=2500"]),
                                      tmp_path)}  # fmt: skip
    assert barred["train/a_s0"].key == jobs["train/a_s0"].key
    assert barred["select/a_s0"].key != jobs["select/a_s0"].key
    assert barred["sweep/g/a@0"].key != jobs["sweep/g/a@0"].key  # it evaluates another pick
    assert job_argv(jobs["select/a_s0"], None)[-1] == "halves"
    assert job_argv(barred["select/a_s0"], None)[-2:] == ["halves", "2500"]


def test_study_runs_skips_what_is_done_and_redoes_only_what_changed(tmp_path):
    path = _study(tmp_path, sweeps=[{"name": "g", "overrides": SWEEP}])
    r = _cli(path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "[study t] 4/4 done, 0 failed" in r.stdout
    rows = _rows(path)
    assert all(row["status"] == "done" for row in rows.values())
    report = tmp_path / "out" / "analysis" / "g" / "report.html"
    assert report.is_file() and "tiny@0" in report.read_text()
    again = _cli(path)
    assert again.returncode == 0 and " done in " not in again.stdout  # nothing ran
    changed = _cli(path, "sweeps.0.overrides=[" + ",".join([*SWEEP[:-1], "kappa=ensemble"]) + "]")
    assert changed.returncode == 0, changed.stderr
    ran = [ln.split(" · ")[1].split(" done")[0] for ln in changed.stdout.splitlines()
           if " done in " in ln]  # fmt: skip
    assert ran == ["sweep/g/tiny@0", "analyse/g"]
    # the stale sweep moved aside (then out of the analysed dir), never deleted
    assert [p.name for p in (tmp_path / "out" / "unused" / "g").iterdir()][0].startswith(
        "tiny@0.old-"
    )
    status = _cli(path, "status", "sweeps.0.overrides=[" + ",".join(
        [*SWEEP[:-1], "kappa=ensemble"]) + "]")  # fmt: skip
    assert "4 done; time spent" in status.stdout


def test_a_failed_job_is_reported_with_its_reason_and_blocks_its_dependants(tmp_path):
    path = _study(tmp_path, recipes=[{"name": "bad", "overrides": [*TRAIN, "agent.lr=-1"]}],
                  sweeps=[{"name": "g", "overrides": SWEEP}])  # fmt: skip
    r = _cli(path)
    assert r.returncode == 1
    rows = _rows(path)
    assert rows["train/bad_s0"]["status"] == "failed"
    assert "agent.lr=-1.0: must be > 0" in rows["train/bad_s0"]["reason"]
    assert rows["select/bad_s0"]["status"] == "pending"
    table = _cli(path, "status").stdout
    assert "failed" in table and "agent.lr=-1.0: must be > 0" in table


def _pids_with(text: str) -> list[int]:
    out = subprocess.run(["pgrep", "-f", text], capture_output=True, text=True).stdout
    return [int(p) for p in out.split() if int(p) != os.getpid()]


def test_sigterm_stops_every_process_and_a_rerun_resumes_the_training(tmp_path):
    long = ["agent.total_frames=400000", "agent.num_envs=4", "agent.rollout_len=64",
            "agent.checkpoint_interval=2048"]  # fmt: skip
    path = _study(tmp_path, recipes=[{"name": "long", "overrides": long}])
    proc = subprocess.Popen([sys.executable, "-m", "epistrap.cli", "study", str(path)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    log = tmp_path / "out" / "train" / "long_s0" / "train_log.csv"
    deadline = time.time() + 120
    while not (log.is_file() and len(log.read_text().splitlines()) > 2) and time.time() < deadline:
        time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    out, _ = proc.communicate(timeout=180)
    assert proc.returncode == 128 + signal.SIGTERM
    assert "resume: epistrap study" in out
    time.sleep(1)
    assert _pids_with(str(tmp_path / "out")) == []  # no worker left behind
    row = _rows(path)["train/long_s0"]
    assert row["status"] == "interrupted" and "SIGTERM at" in row["reason"]
    job = expand(load_study(str(path)), tmp_path / "out")[0]
    assert f"resume={job.dir / 'checkpoint.pt'}" in job_argv(job, load_study(str(path)))


def test_submitit_local_records_the_true_status_of_a_failing_and_a_killed_job(tmp_path):
    pytest.importorskip("submitit")
    slow = ["agent.total_frames=400000", "agent.num_envs=4", "agent.rollout_len=64"]
    path = _study(tmp_path, launcher="submitit_local", recipes=[
        {"name": "ok", "overrides": TRAIN}, {"name": "bad", "overrides": [*TRAIN, "agent.lr=-1"]},
        {"name": "killed", "overrides": slow}])  # fmt: skip
    proc = subprocess.Popen([sys.executable, "-m", "epistrap.cli", "study", str(path)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    victim = tmp_path / "out" / "train" / "killed_s0" / "train_log.csv"
    deadline = time.time() + 180
    while not victim.is_file() and time.time() < deadline:
        time.sleep(0.5)
    for pid in _pids_with(f"hydra.run.dir={victim.parent}"):
        os.kill(pid, signal.SIGKILL)
    out, err = proc.communicate(timeout=300)
    rows = _rows(path)
    assert rows["train/ok_s0"]["status"] == "done", out + err
    assert rows["train/bad_s0"]["status"] == "failed"
    assert "agent.lr=-1.0: must be > 0" in rows["train/bad_s0"]["reason"]
    assert rows["train/killed_s0"]["status"] == "failed"  # the engine's word is not taken
    # the rerun does only the failed ones (the bad recipe fixed)
    fixed = ["recipes.1.overrides=[" + ",".join(TRAIN) + "]",
             "recipes.2.overrides=[" + ",".join(TRAIN) + "]"]  # fmt: skip
    r = _cli(path, *fixed)
    assert r.returncode == 0, r.stdout + r.stderr
    ran = [ln.split(" · ")[1].split(" ")[0] for ln in r.stdout.splitlines() if " in " in ln
           and ln.startswith("[study")]  # fmt: skip
    assert "train/ok_s0" not in ran and {"train/bad_s0", "train/killed_s0"} <= set(ran)


def test_two_studies_into_one_directory_do_each_job_once(tmp_path):
    path = _study(tmp_path, recipes=[{"name": "tiny", "overrides": TRAIN, "seeds": [0, 1]}])
    procs = [subprocess.Popen([sys.executable, "-m", "epistrap.cli", "study", str(path)],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]  # fmt: skip
    for p in procs:
        p.communicate(timeout=300)
    rows = _rows(path)
    assert all(r["status"] == "done" for r in rows.values()), rows
    for seed in (0, 1):
        log = (tmp_path / "out" / "train" / f"tiny_s{seed}" / "study_job.log").read_text()
        assert log.count("$ epistrap train") == 1


@pytest.mark.parametrize(
    "body, message",
    [({"name": "x", "recipes": [{"name": "a", "overides": []}]},
      "key 'overides': Key 'overides' not in 'RecipeConfig' (valid: name, overrides, seeds"),
     ({"name": "x", "sweeps": [{"name": "g", "episodes": 3}]}, "key 'episodes'"),
     ({"name": "x", "recipes": [{"name": "a", "select": "best"}]},
      "recipes.0.select='best': expected one of last, rule, halves"),
     ({"name": "x", "recipes": [{"name": "a", "min_r_c1": 2500}]},
      "recipes.0.min_r_c1=2500: only with select: rule or halves"),
     ({"name": "x", "launcher": "ray"}, "launcher='ray': expected one of local"),
     ({"name": "x", "shipped": ["nosuch"], "sweeps": [{"name": "g"}]},
      "'nosuch' is not a shipped agent"),
     ({"name": "x", "sweeps": [{"name": "g"}]}, "sweeps but no agents"),
     ({"name": "x", "recipes": [{"name": "a"}, {"name": "b", "after": "c"}]},
      "recipes.1.after='c': not an earlier recipe (a)"),
     ({"name": "x", "recipes": [{"name": "a"}, {"name": "b", "after": "a", "seeds": [0, 4]}]},
      "recipes.1.after='a': it has no seed 4"),
     ({"name": "x", "recipes": [{"name": "a", "overrides": ["agent.distil.expert={after}"]}]},
      "recipes.0.overrides: {after} without recipes.0.after")],
)  # fmt: skip
def test_a_bad_study_file_is_a_one_line_error(tmp_path, body, message):
    path = tmp_path / "bad.yaml"
    path.write_text(json.dumps({"dir": str(tmp_path / "o"), **body}))
    r = _cli(path, timeout=60)
    assert r.returncode == 2 and message in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


def test_a_stage_continues_its_parents_run_and_is_keyed_by_it(tmp_path):
    """after: the child's train job depends on the parent's of the same seed, starts from its
    checkpoint (resume=, and {after} in an override), and changes key when the parent does."""
    recipes = [{"name": "spec", "overrides": TRAIN, "seeds": [0, 1]},
               {"name": "wide", "after": "spec", "seeds": [1],
                "overrides": [*TRAIN[1:], "agent.total_frames=1024", "+x={after}"]}]  # fmt: skip
    path = _study(tmp_path, recipes=recipes)
    jobs = {j.id: j for j in expand(load_study(str(path)), tmp_path / "out")}
    child, parent = jobs["train/wide_s1"], jobs["train/spec_s1"]
    assert child.deps == [parent]
    argv = job_argv(child, None)
    ckpt = str(parent.dir / "checkpoint.pt")
    assert f"resume={ckpt}" in argv and f"+x={ckpt}" in argv
    changed = {j.id: j.key for j in expand(load_study(str(path), ["recipes.0.seeds=[1]"]),
                                           tmp_path / "out")}  # fmt: skip
    assert changed["train/wide_s1"] == child.key  # the seed-1 parent did not change
    more = {j.id: j.key for j in expand(load_study(str(path), [
        "recipes.0.overrides=[agent.total_frames=256,agent.num_envs=4,agent.rollout_len=64]"]),
        tmp_path / "out")}  # fmt: skip
    assert more["train/wide_s1"] != child.key and more["train/spec_s1"] != parent.key
    (child.dir).mkdir(parents=True)
    (child.dir / "checkpoint.pt").write_bytes(b"")  # interrupted: it continues from its own
    assert f"resume={child.dir / 'checkpoint.pt'}" in job_argv(child, None)
    assert f"resume={ckpt}" not in job_argv(child, None)


def test_a_study_runs_seed_by_seed_each_agent_swept_once_trained(tmp_path):
    """A chain of stages runs seed-major (spec_s0, wide_s0, then seed 1), each agent's sweep right
    after its select, a fixed checkpoint's first: a long study's first seed is complete first."""
    recipes = [{"name": "spec", "overrides": TRAIN, "seeds": [0, 1]},
               {"name": "wide", "after": "spec", "overrides": TRAIN, "seeds": [0, 1]}]  # fmt: skip
    path = _study(tmp_path, recipes=recipes, checkpoints={"old@0": str(tmp_path / "c.pt")},
                  sweeps=[{"name": "g", "overrides": SWEEP}])  # fmt: skip
    ids = [j.id for j in expand(load_study(str(path)), tmp_path / "out")]
    assert ids == ["sweep/g/old@0",
                   "train/spec_s0", "select/spec_s0", "sweep/g/spec@0",
                   "train/wide_s0", "select/wide_s0", "sweep/g/wide@0",
                   "train/spec_s1", "select/spec_s1", "sweep/g/spec@1",
                   "train/wide_s1", "select/wide_s1", "sweep/g/wide@1", "analyse/g"]  # fmt: skip
    # the analysis lists its sweeps as studies did before they ran seed by seed (recipe-major,
    # fixed agents last), so an analysis done then keeps its key
    analysis = expand(load_study(str(path)), tmp_path / "out")[-1]
    assert [d.name for d in analysis.deps] == ["g/spec@0", "g/spec@1", "g/wide@0", "g/wide@1",
                                               "g/old@0"]  # fmt: skip


def test_a_two_stage_study_trains_the_second_on_from_the_first(tmp_path):
    recipes = [{"name": "spec", "overrides": TRAIN},
               {"name": "wide", "after": "spec",
                "overrides": [*TRAIN[1:], "agent.total_frames=1024"]}]  # fmt: skip
    path = _study(tmp_path, recipes=recipes)
    r = _cli(path)
    assert r.returncode == 0, r.stdout + r.stderr
    train = tmp_path / "out" / "train"
    first = json.loads((train / "spec_s0" / "summary.json").read_text())
    second = json.loads((train / "wide_s0" / "summary.json").read_text())
    assert first["frames"] == 512 and second["frames"] == 1024
    assert second["resumed_from"] == str(train / "spec_s0" / "checkpoint.pt")
    log = (train / "wide_s0" / "train_log.csv").read_text().splitlines()
    assert log[1].startswith("256,")  # the parent's rows, then this stage's from 768 on
    assert [ln.split(",")[0] for ln in log[1:]] == ["256", "512", "768", "1024"]


def test_a_study_of_checkpoints_alone_sweeps_each_by_its_label(tmp_path):
    ckpt = tmp_path / "c.pt"
    path = _study(tmp_path, recipes=[], checkpoints={"mine@0": str(ckpt), "other@1": str(ckpt)},
                  sweeps=[{"name": "g", "overrides": SWEEP}])  # fmt: skip
    jobs = expand(load_study(str(path)), tmp_path / "out")
    assert [j.name for j in jobs] == ["g/mine@0", "g/other@1", "g"]


def test_a_checkpoint_of_a_run_still_training_is_named_before_the_study_runs(tmp_path):
    from epistrap.study.state import unfinished_run

    run = tmp_path / "run"
    run.mkdir()
    ckpt, summary = run / "checkpoint.pt", run / "summary.json"
    ckpt.write_bytes(b"x")
    assert unfinished_run(ckpt) == ""  # not a training run's dir: nothing to say
    (run / "train_log.csv").write_text("frames\n1\n")
    assert "no summary.json" in unfinished_run(ckpt)
    summary.write_text(json.dumps({"status": "ok"}))
    os.utime(ckpt, (time.time() - 60, time.time() - 60))
    assert unfinished_run(ckpt) == ""  # finished: the summary came after the checkpoint
    os.utime(ckpt, None)
    os.utime(summary, (time.time() - 60, time.time() - 60))
    assert "newer than" in unfinished_run(ckpt)  # a resumed run checkpointed since
    summary.write_text(json.dumps({"status": "interrupted"}))
    assert "'interrupted'" in unfinished_run(ckpt)
    path = _study(tmp_path, recipes=[], checkpoints={"mine@0": str(ckpt)},
                  sweeps=[{"name": "g", "overrides": SWEEP}])  # fmt: skip
    r = _cli(path, timeout=120)  # the sweep fails (not a checkpoint); the warning came first
    assert f"warning: checkpoints.mine@0={ckpt}: its run's summary.json says" in r.stdout


def test_a_missing_checkpoint_fails_its_sweep_at_once_and_the_study_goes_on(tmp_path):
    path = _study(tmp_path, checkpoints={"gone@0": str(tmp_path / "no.pt")},
                  sweeps=[{"name": "g", "overrides": SWEEP}])  # fmt: skip
    r = _cli(path, timeout=300)
    assert r.returncode != 0
    missing = f"checkpoint {tmp_path / 'no.pt'} does not exist"
    assert f"sweep/g/gone@0 failed in 0m00s: {missing}" in r.stdout  # before any shard ran
    rows = _rows(path)
    assert rows["sweep/g/gone@0"]["status"] == "failed"
    assert rows["train/tiny_s0"]["status"] == rows["sweep/g/tiny@0"]["status"] == "done"
    assert rows["sweep/g/gone@0"]["reason"] == missing


def test_unknown_override_key_and_study_name_are_one_line_errors(tmp_path):
    path = _study(tmp_path)
    with pytest.raises(EpistrapError, match="no key 'recipes.0.sedes'"):
        load_study(str(path), ["recipes.0.sedes=[1]"])
    with pytest.raises(EpistrapError, match="no conf/study/nosuch.yaml"):
        load_study("nosuch")
    r = _cli(path, "--dir", "/proc/no/such/dir")
    assert r.returncode == 2 and "cannot be created" in r.stderr


@pytest.mark.parametrize("name", sorted(p.stem for p in (Path(__file__).parent.parent / "conf"
                                                         / "study").glob("*.yaml")))  # fmt: skip
def test_every_shipped_study_file_loads_and_expands(tmp_path, name):
    study = load_study(name, [f"dir={tmp_path}"])
    jobs = expand(study, tmp_path)
    assert jobs and jobs[-1].stage == "analyse"
    assert len({j.dir for j in jobs}) == len(jobs)  # no two jobs share a dir


def _children(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_sigterm_to_multirun_ends_its_loky_workers(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "epistrap.cli", "multirun", "sweep=tiny",
                             "episodes=2", "env.max_episode_steps=1000", "hydra.launcher.n_jobs=2",
                             "hydra.launcher.batch_jobs=1", f"hydra.sweep.dir={tmp_path / 's'}"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    deadline, workers = time.time() + 90, []
    while time.time() < deadline and len(workers) < 2:
        workers = [p for p in _children(proc.pid)
                   if "loky" in Path(f"/proc/{p}/cmdline").read_text(errors="replace")]  # fmt: skip
        time.sleep(0.3)
    assert len(workers) >= 2
    time.sleep(2)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM
    assert "stopped by SIGTERM: every worker ended" in err
    time.sleep(1)
    assert not [p for p in workers if _alive(p)]


@pytest.mark.parametrize(
    "argv, message",
    [(["evaluate", "hydra.run.dir=/proc/no/such", "episodes=1"],
      "hydra.run.dir=/proc/no/such: cannot be created"),
     (["multirun", "sweep=tiny", "hydra.sweep.dir=/proc/no/such"],
      "hydra.sweep.dir=/proc/no/such: cannot be created"),
     (["train", "hydra.run.dir={file}"], "exists and is not a directory")],
)  # fmt: skip
def test_an_output_dir_that_cannot_be_created_is_one_line(tmp_path, argv, message):
    (tmp_path / "f").write_text("")
    argv = [a.format(file=tmp_path / "f") for a in argv]
    r = subprocess.run([sys.executable, "-m", "epistrap.cli", *argv], capture_output=True,
                       text=True, timeout=120)  # fmt: skip
    assert r.returncode == 2 and message.format(file=tmp_path / "f") in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_progress_off_a_terminal_is_plain_lines_at_a_modest_rate(tmp_path):
    """`epistrap train` writing to a file (not a terminal): no carriage returns, at most one line
    per EPISTRAP_PROGRESS_S seconds with frames, rate and ETA (not one per batch, however fast
    or slow this machine is), and a last line at the end."""
    env = {**os.environ, "EPISTRAP_PROGRESS_S": "1.0"}
    t0 = time.perf_counter()
    with open(tmp_path / "log", "w") as log:
        subprocess.run([sys.executable, "-m", "epistrap.cli", "train", "agent.total_frames=4096",
                        "agent.num_envs=4", "agent.rollout_len=16", "agent.num_minibatches=2",
                        f"hydra.run.dir={tmp_path / 'run'}"], stdout=log, stderr=log, env=env,
                       check=True, timeout=300)  # fmt: skip
    wall = time.perf_counter() - t0
    text = (tmp_path / "log").read_text()
    assert "\r" not in text
    lines = [ln for ln in text.splitlines() if " f/s" in ln]
    assert lines and lines[-1].startswith("4,096/4,096 f (100 %)")
    assert any("ETA" in ln for ln in lines[:-1]) or len(lines) == 1
    assert len(lines) <= wall / 1.0 + 2  # the rate: one line a second at most, plus the last
    assert len(lines) < 4096 // 64  # not one line per batch (64 batches of 64 frames)
