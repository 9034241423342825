"""Same numbers before and after a move of the code (issue #39), through the CLI only.

    git worktree add --detach /tmp/before <commit>
    (cd /tmp/before && PYTHONPATH=/tmp/before python benchmarks/layout/same_numbers.py write OUT_A)
    python benchmarks/layout/same_numbers.py write OUT_B
    python benchmarks/layout/same_numbers.py compare OUT_A OUT_B

``write`` runs, each as its own ``epistrap`` command on the same seeds: the representative
evaluate, an adaptive evaluate (DIS, the online ensemble), three policies that read more than the
observation (the previous action: ``robust_single``; the belief's features: ``belief_finetune``;
the exact θ: the RMA teacher with ``oracle_theta=true``), a tiny sweep (4 jobs, one batched
worker), and four short training runs (the default LSTM-PPO, the previous action + the belief's
features, the RMA teacher's true θ, and the off-policy learner). ``compare`` checks every CSV
file of both trees: byte for byte, else column by column with the columns that measure time left
out (:data:`TIMING`); one line per file that differs, exit 1 if any does. Bitwise equality holds
on one machine and one torch build only, which is why this is a before/after script and not a
test against committed files.
"""

from __future__ import annotations

import argparse
import filecmp
import os
import re
import subprocess
import sys
from pathlib import Path

TEACHER = "benchmarks/results/belief_agent/rma/teacher/checkpoint.pt"
EVAL = ["episodes=2", "trace_episodes=1", "progress=false", "env.max_episode_steps=250", "seed=0"]
TRAIN = [
    "agent.num_envs=2", "agent.rollout_len=32", "agent.seq_len=16", "agent.num_minibatches=2",
    "agent.epochs=2", "agent.total_frames=256", "agent.checkpoint_interval=128",
    "agent.vector=sync", "progress=false", "seed=0",
]  # fmt: skip
RUNS: dict[str, list[str]] = {
    "evaluate/representative": ["evaluate", "+stressor=combined", *EVAL],
    "evaluate/adaptive": [
        "evaluate", "checkpoint=adaptive", "+stressor=combined", "regime=adaptive",
        "kappa=dual_ensemble", *EVAL,
    ],
    "evaluate/prev_action": ["evaluate", "checkpoint=robust_single", "+stressor=combined", *EVAL],
    "evaluate/belief": ["evaluate", "checkpoint=belief_finetune", "+stressor=combined", *EVAL],
    "evaluate/oracle_theta": [
        "evaluate", f"checkpoint={TEACHER}", "oracle_theta=true", "+stressor=combined", *EVAL,
    ],
    "sweep/tiny": [
        "multirun", "sweep=tiny", "episodes=2", "env.max_episode_steps=200", "progress=false",
        "hydra.launcher.n_jobs=1",
    ],
    "train/lstm_ppo": ["train", *TRAIN],
    "train/belief_input": [
        "train", "+randomize=grid_single", "agent.prev_action=true",
        "agent.belief_input=walker2d", *TRAIN,
    ],
    "train/teacher": [
        "train", "+randomize=grid_single", "agent.prev_action=true",
        "agent.belief_input=walker2d", "agent.belief_teacher=true", *TRAIN,
    ],
    "train/sac": [
        "train", "agent=sac", "agent.num_envs=2", "agent.rollout_len=50",
        "agent.total_frames=300", "agent.sac.learning_starts=100", "agent.sac.batch_size=16",
        "agent.sac.hidden=[16,16]", "agent.sac.buffer_size=1000",
        "agent.checkpoint_interval=100", "progress=false", "seed=0",
    ],
}  # fmt: skip
#: columns that measure the machine, not the result
TIMING = re.compile(r"(^|_)(time|wall|fps|sec|seconds|elapsed|duration|date|s_per)(_|$)|_s$")


def write(out: Path) -> None:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    for name, (command, *overrides) in RUNS.items():
        where = "hydra.sweep.dir" if command == "multirun" else "hydra.run.dir"
        argv = ["epistrap", command, *overrides, f"{where}={out / name}"]
        done = subprocess.run(argv, env=env, capture_output=True, text=True)
        if done.returncode != 0:
            tail = (done.stderr or done.stdout).strip().splitlines()[-1:] or ["?"]
            sys.exit(f"{name}: {' '.join(argv)} failed (exit {done.returncode}): {tail[0]}")
        print(f"wrote {out / name}", flush=True)


def _differing_columns(fa: Path, fb: Path) -> list[str]:
    import pandas as pd

    a, b = pd.read_csv(fa), pd.read_csv(fb)
    keep = [c for c in a.columns if not TIMING.search(c)]
    if list(a.columns) != list(b.columns) or len(a) != len(b):
        return [f"columns/rows {a.shape} vs {b.shape}"]
    return [c for c in keep if not a[c].equals(b[c])]


def compare(a: Path, b: Path) -> int:
    files = sorted(p.relative_to(a) for p in a.rglob("*.csv"))
    bad = 0
    for rel in files:
        fa, fb = a / rel, b / rel
        if not fb.exists():
            print(f"MISSING {rel}")
            bad += 1
        elif filecmp.cmp(fa, fb, shallow=False):
            print(f"same    {rel}")
        elif TIMING.search(rel.stem):  # a logger's file of one timing scalar
            print(f"same    {rel} (a timing column, left out)")
        elif cols := _differing_columns(fa, fb):
            print(f"DIFFERS {rel}: {', '.join(cols[:8])}")
            bad += 1
        else:
            print(f"same    {rel} (timing columns left out)")
    extra = sorted(
        p.relative_to(b) for p in b.rglob("*.csv") if not (a / p.relative_to(b)).exists()
    )
    for rel in extra:
        print(f"NEW     {rel}")
    print(f"{len(files) - bad} of {len(files)} CSV files the same")
    return 1 if bad else 0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    sub.add_parser("write").add_argument("out", type=Path)
    c = sub.add_parser("compare")
    c.add_argument("a", type=Path)
    c.add_argument("b", type=Path)
    args = p.parse_args()
    if args.cmd == "write":
        write(args.out)
    else:
        sys.exit(compare(args.a, args.b))


if __name__ == "__main__":
    main()
