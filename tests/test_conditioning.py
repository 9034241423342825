"""The belief-conditioned policy input (epistrap/belief/conditioning.py, agent.belief_input):
training (vector wrapper) and evaluation (runner) feed the policy the same features."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

from epistrap.belief.conditioning import BeliefFeatures, BeliefInput

warnings.filterwarnings("ignore")


def _venv(n=2):
    return gym.vector.SyncVectorEnv(
        [lambda: gym.make("Walker2d-v5", max_episode_steps=30) for _ in range(n)],
        autoreset_mode=gym.vector.AutoresetMode.SAME_STEP,
    )


def test_features_in_training_equal_those_the_runner_computes():
    venv = BeliefFeatures(_venv(), "walker2d", 17, "Walker2d-v5")
    f = venv.single_observation_space.shape[0] - 17
    runner_side = BeliefInput("walker2d", 17, 6, 2)
    rng = np.random.default_rng(0)
    obs, _ = venv.reset(seed=0)
    ended = 0
    for _ in range(70):  # two autoresets per env (30-step episodes)
        np.testing.assert_allclose(runner_side.features(obs[:, :17]), obs[:, 17:], atol=1e-6)
        act = rng.uniform(-1, 1, size=(2, 6)).astype(np.float32)
        runner_side.record(act)
        obs, _, term, trunc, info = venv.step(act)
        done = term | trunc
        if done.any():  # the runner restarts those envs as the evaluator would
            runner_side.reset(np.flatnonzero(done))
            ended += int(done.sum())
            final = info["final_obs"][np.flatnonzero(done)[0]]
            assert final.shape == (17 + f,)  # a truncation bootstraps from a full-size obs
    assert ended >= 4 and obs.shape == (2, 17 + f)


def test_a_fresh_episode_starts_the_belief_from_scratch():
    venv = BeliefFeatures(_venv(1), "walker2d", 17, "Walker2d-v5")
    obs, _ = venv.reset(seed=1)
    first = obs[0, 17:].copy()
    fresh = BeliefInput("walker2d", 17, 6, 1)
    np.testing.assert_allclose(fresh.features(obs[:, :17])[0], first, atol=1e-6)
    for _ in range(30):
        obs, _, term, trunc, _ = venv.step(np.ones((1, 6), np.float32))
    assert (term | trunc).all()  # same-step autoreset: obs is the next episode's first
    fresh.reset()
    np.testing.assert_allclose(fresh.features(obs[:, :17])[0], obs[0, 17:], atol=1e-6)


def test_a_belief_agent_checkpoint_trains_evaluates_and_names_other_envs(tmp_path):
    from epistrap.compose import compose_config
    from epistrap.evaluate import evaluate
    from epistrap.train import train
    from epistrap.utils import EpistrapError

    cfg = compose_config("train", ["+randomize=grid_single", "agent.belief_input=walker2d",
                                   "agent.total_frames=512", "agent.num_envs=2",
                                   "agent.rollout_len=64", "progress=false"])  # fmt: skip
    train(cfg, tmp_path / "run")
    ckpt = tmp_path / "run" / "checkpoint.pt"
    ev = compose_config("evaluate", [f"checkpoint={ckpt}", "+stressor=combined", "episodes=1",
                                     "env.max_episode_steps=40", "kappa=none", "progress=false",
                                     "trace_episodes=0"])  # fmt: skip
    summary = evaluate(ev, tmp_path / "eval")
    assert set(summary["R"]) == {"C1", "C2", "C3", "C4"}
    hopper = compose_config("evaluate", [f"checkpoint={ckpt}", "env=hopper", "episodes=1",
                                         "kappa=none", "progress=false"])  # fmt: skip
    with pytest.raises(EpistrapError, match="obs dim"):
        evaluate(hopper, tmp_path / "hopper")
