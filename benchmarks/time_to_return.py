"""Time to a good agent (#36, item 5): wall-clock until a 10-episode deterministic evaluation of
nominal Walker2d-v5 first reaches a mean return of --target (4,000), for epistrap's fastest
recipe and for Stable-Baselines3 with its RL-Zoo hyper-parameters (TD3 by default: the highest
of SB3's Walker2d scores in RL Zoo's benchmark.md after 1M steps, 4,718 against TQC 4,381, SAC
3,863 and PPO 3,479; `--learners epistrap,sb3_td3,sb3_sac` adds SAC), one after the other on
this machine, each with the whole machine and evaluated every --every frames; beside each, its
training frames/s as a ratio to one core's gymnasium step rate measured in the same run.

Training and evaluation alternate by phase, not in parallel: each learner trains for at most
--budget-s seconds of wall-clock, keeping a checkpoint every --every frames with its wall-clock
second; then every checkpoint is evaluated (the evaluation's own time is not counted, for
either). A learner that does not reach the target within its budget is reported as "> budget".

    python benchmarks/time_to_return.py --out benchmarks/results/time_to_return \
        --budget-s 7200 --every 50000
    python benchmarks/time_to_return.py --out /work/runs/ttr --budget-s 2700 \
        --budget-epistrap-s 900 --every 50000   # the shorter run in benchmarks/results
    python benchmarks/time_to_return.py --out /tmp/ttr --budget-s 60 --every 10000   # smoke
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from machine_info import gym_step_rate, machine

EPISODE_SEEDS = range(10)


def episodes_mean(act, make_env) -> float:
    """Mean return of 10 deterministic episodes (seeds 0..9) of ``act(obs) -> action``."""
    returns = []
    for seed in EPISODE_SEEDS:
        env = make_env()
        obs, _ = env.reset(seed=seed)
        act.reset() if hasattr(act, "reset") else None
        total, done = 0.0, False
        while not done:
            obs, r, term, trunc, _ = env.step(act(obs))
            total, done = total + float(r), term or trunc
        returns.append(total)
    return float(np.mean(returns))


class EpistrapPolicy:
    def __init__(self, path: Path):
        from epistrap.api import load_policy

        self.runner = load_policy(path, obs_dim=17).runner(n_envs=1)

    def reset(self):
        self.runner.reset()

    def __call__(self, obs):
        return self.runner.act(np.asarray(obs, dtype=np.float32)[None])[0]


def stop_group(proc: subprocess.Popen) -> None:
    """SIGTERM to the trainer's process group (it stops its collector worker and exits; a
    SIGKILL of the trainer alone would orphan the worker), SIGKILL after a minute."""
    if proc.poll() is not None:
        return
    os.killpg(proc.pid, signal.SIGTERM)
    try:
        proc.wait(timeout=60)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def train_epistrap(out: Path, every: int, budget_s: float, frames: int) -> list[dict]:
    """The fastest recipe: LSTM-PPO, 32 x 64, the lean collector (both cores)."""
    run = out / "epistrap"
    cmd = [sys.executable, "-m", "epistrap.cli", "train", "experiment=learning_curve",
           "agent.collector=lean", f"agent.total_frames={frames}",
           f"agent.checkpoint_interval={every}", "agent.keep_checkpoints=true",
           "progress=false", f"hydra.run.dir={run}"]  # fmt: skip
    log = open(out / "epistrap_train.log", "w")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        proc.wait(timeout=budget_s)
    except subprocess.TimeoutExpired:
        pass  # the budget is spent; the checkpoints kept so far are the curve
    finally:  # also on Ctrl-C / SIGTERM of this script: never leave the trainer behind
        stop_group(proc)
        log.close()
    import pandas as pd

    log = pd.read_csv(run / "train_log.csv")
    rows = []
    for ckpt in sorted((run / "checkpoints").glob("frames_*.pt")):
        f = int(ckpt.stem.split("_")[1])
        wall = float(log.loc[log.frames <= f, "wall_s"].iloc[-1])
        rows.append({"frames": f, "wall_s": wall, "checkpoint": str(ckpt)})
    return rows


def sb3_model(algo: str):
    """RL Zoo's Walker2d hyper-parameters (its MuJoCo defaults): TD3 MlpPolicy 400x300,
    learning_starts 10,000, Gaussian action noise std 0.1; SAC MlpPolicy 256x256,
    learning_starts 10,000; the rest each algorithm's defaults. Torch's default threads (what
    a user gets)."""
    import gymnasium as gym
    from stable_baselines3 import SAC, TD3
    from stable_baselines3.common.noise import NormalActionNoise

    env = gym.make("Walker2d-v5")
    if algo == "td3":
        noise = NormalActionNoise(np.zeros(6), 0.1 * np.ones(6))
        return TD3("MlpPolicy", env, learning_starts=10_000, action_noise=noise, seed=0)
    return SAC("MlpPolicy", env, learning_starts=10_000, seed=0, verbose=0)


def train_sb3(out: Path, every: int, budget_s: float, frames: int, algo: str) -> list[dict]:
    from stable_baselines3.common.callbacks import BaseCallback

    run = out / f"sb3_{algo}"
    run.mkdir(parents=True, exist_ok=True)
    rows: list[dict] = []
    t0 = time.perf_counter()

    class Keep(BaseCallback):
        def keep(self) -> None:
            path = run / f"steps_{self.num_timesteps:08d}.zip"
            self.model.save(path)
            rows.append({"frames": self.num_timesteps, "wall_s": time.perf_counter() - t0,
                         "checkpoint": str(path)})  # fmt: skip

        def _on_step(self) -> bool:
            if self.num_timesteps % every == 0:
                self.keep()
            if time.perf_counter() - t0 < budget_s:
                return True
            if not rows or rows[-1]["frames"] != self.num_timesteps:
                self.keep()  # where the budget ended
            return False

    model = sb3_model(algo)
    model.learn(frames, callback=Keep())
    return rows


def evaluate(rows: list[dict], kind: str, target: float) -> dict:
    import gymnasium as gym

    make = lambda: gym.make("Walker2d-v5")  # noqa: E731
    for row in rows:
        if kind == "epistrap":
            act = EpistrapPolicy(Path(row["checkpoint"]))
        else:
            import stable_baselines3

            model = getattr(stable_baselines3, kind.upper()).load(row["checkpoint"])
            act = lambda o, m=model: m.predict(o, deterministic=True)[0]  # noqa: E731
        row["eval_return"] = episodes_mean(act, make)
        print(f"{kind} {row['frames']:>9,} frames {row['wall_s']:7.0f} s: {row['eval_return']:.0f}",
              flush=True)  # fmt: skip
        if row["eval_return"] >= target:
            break  # the first checkpoint at the target decides
    hit = next((r for r in rows if r.get("eval_return", -1e9) >= target), None)
    last = rows[-1] if rows else {"frames": 0, "wall_s": float("nan")}
    return {"curve": rows, "reached": hit is not None,
            "wall_s_to_target": hit["wall_s"] if hit else None,
            "frames_to_target": hit["frames"] if hit else None,
            "frames_per_s": last["frames"] / max(last["wall_s"], 1e-9)}  # fmt: skip


def plot(result: dict, path: Path) -> None:
    """Evaluation return against training wall-clock, one line per learner, the target dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    names = result.get("learners") or [n for n in ("epistrap", "sb3_td3", "sb3_sac") if n in result]
    for name in names:
        curve = [r for r in result[name]["curve"] if "eval_return" in r]
        ax.plot([r["wall_s"] / 60 for r in curve], [r["eval_return"] for r in curve], ".-",
                label=f"{name} ({result[name]['frames_per_s']:.0f} frames/s)")  # fmt: skip
    ax.axhline(result["target"], ls="--", c="grey", lw=1)
    ax.set_xlabel("training wall-clock (min)")
    ax.set_ylabel("10-episode deterministic return")
    ax.set_title("nominal Walker2d-v5: time to a good agent")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--target", type=float, default=4000.0)
    p.add_argument("--every", type=int, default=50_000)
    p.add_argument("--budget-s", type=float, default=7200.0)
    p.add_argument("--frames", type=int, default=10_000_000, help="cap on each learner's frames")
    p.add_argument("--budget-epistrap-s", type=float, default=None,
                   help="epistrap's own budget (default --budget-s)")  # fmt: skip
    p.add_argument("--learners", default="epistrap,sb3_td3")
    p.add_argument("--plot-only", action="store_true", help="redraw OUT's figure from its JSON")
    args = p.parse_args()
    if args.plot_only:
        plot(json.loads((args.out / "time_to_return.json").read_text()),
             args.out / "time_to_return.png")  # fmt: skip
        return
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # so `finally` stops the trainer
    args.out.mkdir(parents=True, exist_ok=True)
    gym_before = gym_step_rate(10.0)
    result = {"command": " ".join(["python", *sys.argv]), "machine": machine(),
              "target": args.target, "every": args.every, "budget_s": args.budget_s}  # fmt: skip
    learners = args.learners.split(",")
    for name in learners:
        if name not in ("epistrap", "sb3_td3", "sb3_sac"):
            sys.exit(f"time_to_return: --learners {name!r}: expected epistrap, sb3_td3 or sb3_sac")
    budgets = {n: args.budget_s for n in learners}
    if args.budget_epistrap_s is not None:
        budgets["epistrap"] = args.budget_epistrap_s
    result["budget_s"], result["learners"] = budgets, learners
    for name in learners:
        if name == "epistrap":
            rows = train_epistrap(args.out, args.every, budgets[name], args.frames)
            result[name] = evaluate(rows, "epistrap", args.target)
        else:
            algo = name.split("_", 1)[1]
            rows = train_sb3(args.out, args.every, budgets[name], args.frames, algo)
            result[name] = evaluate(rows, algo, args.target)
    result["gym_step_rate"] = (gym_before + gym_step_rate(10.0)) / 2
    for name in learners:
        r = result[name]
        r["frames_per_s_over_gym"] = r["frames_per_s"] / result["gym_step_rate"]
        when = f"{r['wall_s_to_target']:.0f} s" if r["reached"] else f"> {budgets[name]:.0f} s"
        print(f"{name}: {args.target:.0f} reached at {when}; {r['frames_per_s']:.0f} frames/s = "
              f"{r['frames_per_s_over_gym']:.2f}x one core's gymnasium rate")  # fmt: skip
    (args.out / "time_to_return.json").write_text(json.dumps(result, indent=2, default=str))
    plot(result, args.out / "time_to_return.png")


if __name__ == "__main__":
    main()
