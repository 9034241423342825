"""A tiny synthetic system whose θ is exactly identifiable from one transition, for tests and
as the smallest worked example of the belief pipeline: x_{t+1} = x_t + θ·a_t, θ ∈ {1, 2} drawn
per episode (θ = 1 is nominal, θ = 2 is the ``gear`` kind with scale 2), a_t ∈ [0.5, 1].
From row 1 on, (x_1 − x_0) / a_0 = θ: a belief that has learned should name it from there.
"""

from __future__ import annotations

import numpy as np

from epistrap.belief.data import pack
from epistrap.belief.spec import BeliefSpec

TOY_SPEC = BeliefSpec(
    obs_dim=1,
    act_dim=1,
    env_id="toy-1d",
    dyn_kinds=("nominal", "gear"),
    obs_kinds=("none",),
    heads=("dyn_kind", "scale"),
)


def toy_episode(theta: float, steps: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """One episode in the row layout of ``epistrap/rl/belief_data.py`` (θ of row 0 nominal:
    no transition yet)."""
    a = rng.uniform(0.5, 1.0, steps)
    x = rng.uniform(-1, 1) + np.concatenate([[0.0], np.cumsum(theta * a)])
    act = np.concatenate([a, [0.0]])
    th = np.full(steps + 1, float(theta))
    th[0] = 1.0
    return {
        "obs": x[:, None].astype(np.float32),
        "act": act[:, None].astype(np.float32),
        "theta": th[:, None].astype(np.float32),
        "obs_kind": np.zeros(steps + 1, dtype=np.int8),
        "hidden": np.zeros((steps + 1, 1), dtype=bool),
    }


def toy_data(episodes: int, steps: int = 20, seed: int = 0) -> dict[str, np.ndarray]:
    """``episodes`` episodes of ``steps`` transitions, θ = 1 or 2 with probability 1/2."""
    rng = np.random.default_rng(seed)
    eps, metas = [], []
    for i in range(episodes):
        theta = float(rng.choice([1.0, 2.0]))
        eps.append(toy_episode(theta, steps, rng))
        metas.append(
            {
                "env": 0,
                "episode": i,
                "policy": "random",
                "noise": 0.0,
                "onset": 0,
                "observation": "none",
                "dynamics": "none" if theta == 1 else "gear:2",
            }
        )
    return pack(eps, metas)
