"""Train the SB3 PPO agent of the README leaderboard (the "bring your own agent" example): SB3's
default PPO (64x64 MLP) with a larger minibatch (256, cheap on 2 cores) and VecNormalize, on the
registered stressed id epistrap/Walker2d-C4-v0 (mask:1 + action_delay:1 from t = 50).

    python benchmarks/suites/train_sb3.py --steps 200000 --out runs/sb3_ppo_c4
    epistrap evaluate agent_source=sb3:runs/sb3_ppo_c4/model.zip+runs/sb3_ppo_c4/vecnormalize.pkl

Checkpoints every 50k steps (model + statistics), so a killed run keeps what it learned;
``--resume`` continues from the last one.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import torch

import epistrap  # noqa: F401 - registers epistrap/Walker2d-C*-v0


def main() -> None:
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--env", default="epistrap/Walker2d-C4-v0")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--resume", action="store_true")
    a = ap.parse_args()
    torch.set_num_threads(1)
    a.out.mkdir(parents=True, exist_ok=True)
    venv = DummyVecEnv([lambda: gym.make(a.env)])
    if a.resume and (a.out / "model.zip").exists():
        venv = VecNormalize.load(str(a.out / "vecnormalize.pkl"), venv)
        model = PPO.load(a.out / "model.zip", env=venv)
    else:
        venv = VecNormalize(venv, gamma=0.99)
        model = PPO("MlpPolicy", venv, seed=a.seed, batch_size=256, verbose=0)
    while model.num_timesteps < a.steps:
        model.learn(50_000, reset_num_timesteps=False)
        model.save(a.out / "model.zip")
        venv.save(str(a.out / "vecnormalize.pkl"))
        print(f"{model.num_timesteps} steps -> {a.out}", flush=True)


if __name__ == "__main__":
    main()
