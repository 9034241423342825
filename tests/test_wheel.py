"""What a wheel of epistrap ships (issue #37): the reference families' run-time files (weights,
summary, calibration) and the belief, not their training logs, Hydra records or the belief
agent's research steps; conf/ and the Hydra plugin with it."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FAMILIES = ("nominal", "robust_single", "robust_joint", "adaptive", "belief_finetune",
            "belief_rma_zero", "robust_gait")  # fmt: skip
LEFT_OUT = ("train_log.csv", "train_episodes.csv.gz", "selection.csv", "/.hydra/")


@pytest.fixture(scope="module")
def wheel_names(tmp_path_factory) -> list[str]:
    src, out = tmp_path_factory.mktemp("src"), tmp_path_factory.mktemp("wheel")
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    for name in ("epistrap", "hydra_plugins", "conf"):
        shutil.copytree(ROOT / name, src / name, symlinks=True,
                        ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))  # fmt: skip
    done = subprocess.run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps",
                           "--no-build-isolation", "-q", "-w", str(out)],
                          capture_output=True, text=True, timeout=600)  # fmt: skip
    if done.returncode != 0:
        pytest.skip(f"cannot build a wheel here: {done.stderr.strip()[-200:]}")
    (whl,) = out.glob("*.whl")
    return zipfile.ZipFile(whl).namelist()


def test_the_wheel_ships_every_family_seed_with_its_run_time_files(wheel_names):
    from epistrap import paths

    names = set(wheel_names)
    for family in FAMILIES:
        seeds = paths.family_seeds(family)
        assert len(seeds) == 3, family
        for seed in seeds:
            folder = paths.agent_dir(paths.agent_id(family, seed)).name
            for f in ("checkpoint.pt", "summary.json", "calibration.json",
                      "regime/calibrated.yaml"):  # fmt: skip
                assert f"epistrap/assets/{folder}/{f}" in names, (family, seed, f)
    assert "epistrap/assets/walker2d_belief/belief.pt" in names
    assert "epistrap/conf/train.yaml" in names and "epistrap/conf/study/families.yaml" in names
    assert "hydra_plugins/epistrap_batched_launcher/batched_launcher.py" in names


def test_the_wheel_leaves_out_logs_records_and_research_steps(wheel_names):
    assets = [n for n in wheel_names if n.startswith("epistrap/assets/")]
    assert not [n for n in assets if any(x in n for x in LEFT_OUT)]
    assert not [n for n in assets if "/walker2d_belief_agent/" in n or "/walker2d_belief_rma/" in n]
