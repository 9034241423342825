"""What the benchmarks record of the machine they ran on, and the gymnasium Walker2d step rate
every speed figure is a ratio to (measured in the same run)."""

from __future__ import annotations

import os
import platform
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent


def gym_step_rate(seconds: float) -> float:
    """Plain stepping: random actions would end episodes every ~20 steps and time resets instead."""
    import gymnasium as gym

    env = gym.make("Walker2d-v5", terminate_when_unhealthy=False)
    env.reset(seed=0)
    env.action_space.seed(0)
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        n += 1
        if term or trunc:
            env.reset()
    return n / (time.perf_counter() - t0)


def machine() -> dict:
    import gymnasium
    import mujoco
    import torch
    import torchrl

    cpu = ""
    try:
        cpu = next(
            ln.split(":", 1)[1].strip()
            for ln in open("/proc/cpuinfo")
            if ln.startswith("model name")
        )
    except (OSError, StopIteration):
        pass
    versions = {
        "python": platform.python_version(),
        "torch": torch.__version__,
        "torchrl": torchrl.__version__,
        "gymnasium": gymnasium.__version__,
        "mujoco": mujoco.__version__,
    }
    try:
        import sb3_contrib
        import stable_baselines3

        versions.update(
            stable_baselines3=stable_baselines3.__version__, sb3_contrib=sb3_contrib.__version__
        )
    except ImportError:
        pass
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "torch_threads_train": 1,
        "torch_threads_evaluate": 1,
        "platform": platform.platform(),
        "versions": versions,
        "commit": commit,
    }
