"""SIGTERM / SIGINT during `epistrap train`: checkpoint at the last finished batch, one line,
non-zero exit; the printed resume command continues to the same frame column."""

from __future__ import annotations

import json
import os
import shlex
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest
import torch

TINY = ["agent.num_envs=4", "agent.rollout_len=16", "agent.seq_len=8", "agent.epochs=1",
        "agent.num_minibatches=1", "agent.total_frames=1280", "agent.checkpoint_interval=0",
        "env.max_episode_steps=40", "progress=false"]  # fmt: skip


def _cmd(run_dir, *extra):
    code = "from epistrap.cli import main; main()"
    return [sys.executable, "-c", code, "train", *TINY, f"hydra.run.dir={run_dir}", *extra]


def _wait_for_rows(log, rows: int, proc, timeout: float = 120.0) -> None:
    t0 = time.time()
    while time.time() - t0 < timeout:
        if log.is_file() and len(pd.read_csv(log)) >= rows:
            return
        if proc.poll() is not None:
            pytest.fail(f"train ended before {rows} rows: {proc.communicate()}")
        time.sleep(0.2)
    pytest.fail("no train_log rows in time")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_checkpoints_the_last_batch_and_resume_completes_the_log(tmp_path, sig):
    run = tmp_path / "run"
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    proc = subprocess.Popen(_cmd(run), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)  # fmt: skip
    _wait_for_rows(run / "train_log.csv", 2, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + sig
    lines = [ln for ln in err.splitlines() if ln.startswith("epistrap:")]
    assert len(lines) == 1 and lines[0].startswith(f"epistrap: error: {sig.name} at ")
    log = pd.read_csv(run / "train_log.csv")
    ckpt = torch.load(run / "checkpoint.pt", weights_only=False)
    assert ckpt["frames"] == log.frames.iloc[-1] < 1280  # the checkpoint is the last logged batch
    assert json.loads((run / "summary.json").read_text())["status"] == "interrupted"
    resume = shlex.split(lines[0].split("resume: ", 1)[1])
    assert resume[:2] == ["epistrap", "train"] and resume[-1] == f"resume={run}/checkpoint.pt"
    done = subprocess.run([*_cmd(run)[:3], *resume[1:]], capture_output=True, text=True,
                          env=env, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    log = pd.read_csv(run / "train_log.csv")
    assert log.frames.tolist() == list(range(64, 1281, 64))  # the uninterrupted run's frames
    assert log.wall_s.is_monotonic_increasing  # wall-clock goes on from the checkpoint's row
    assert json.loads((run / "summary.json").read_text())["status"] == "ok"
