"""The belief-conditioned policy input (agent.belief_input: the belief block of
epistrap/policy/inputs.py over epistrap/belief/conditioning.py): training (vector wrapper) and
evaluation (runner) feed the policy the same features."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

from epistrap.policy.inputs import InputContext, InputsWrapper, PolicyInputs

warnings.filterwarnings("ignore")


def _venv(n=2):
    return gym.vector.SyncVectorEnv(
        [lambda: gym.make("Walker2d-v5", max_episode_steps=30) for _ in range(n)],
        autoreset_mode=gym.vector.AutoresetMode.SAME_STEP,
    )


def _ctx():
    return InputContext(17, -np.ones(6), np.ones(6), "walker2d", "Walker2d-v5")


def _wrapped(n=2, names=("belief",)):
    return InputsWrapper(_venv(n), PolicyInputs(list(names), _ctx(), n))


@pytest.mark.parametrize("names", [("belief",), ("prev_action", "belief")])
def test_inputs_in_training_equal_those_the_runner_computes(names):
    venv = _wrapped(2, names)
    f = venv.single_observation_space.shape[0] - 17
    runner_side = PolicyInputs(list(names), _ctx(), 2)  # what PolicyRunner.act appends
    rng = np.random.default_rng(0)
    obs, _ = venv.reset(seed=0)
    ended = 0
    for _ in range(70):  # two autoresets per env (30-step episodes)
        np.testing.assert_allclose(runner_side.observe(obs[:, :17]), obs, atol=1e-6)
        act = rng.uniform(-1, 1, size=(2, 6)).astype(np.float32)
        runner_side.record(act)
        obs, _, term, trunc, info = venv.step(act)
        done = term | trunc
        if done.any():  # the runner restarts those envs as the evaluator would
            runner_side.reset(np.flatnonzero(done))
            ended += int(done.sum())
            i = np.flatnonzero(done)[0]
            final = info["final_obs"][i]
            assert final.shape == (17 + f,)  # a truncation bootstraps from a full-size obs
            if "prev_action" in names:  # the ended episode's last action, not the reset's zeros
                np.testing.assert_allclose(final[17:23], act[i], atol=1e-6)
    assert ended >= 4 and obs.shape == (2, 17 + f)


def test_a_fresh_episode_starts_the_belief_from_scratch():
    venv = _wrapped(1)
    obs, _ = venv.reset(seed=1)
    first = obs[0, 17:].copy()
    fresh = PolicyInputs(["belief"], _ctx(), 1)
    np.testing.assert_allclose(fresh.observe(obs[:, :17])[0, 17:], first, atol=1e-6)
    for _ in range(30):
        obs, _, term, trunc, _ = venv.step(np.ones((1, 6), np.float32))
    assert (term | trunc).all()  # same-step autoreset: obs is the next episode's first
    fresh.reset()
    np.testing.assert_allclose(fresh.observe(obs[:, :17])[0, 17:], obs[0, 17:], atol=1e-6)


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


PRIVILEGED_WORDS = ("privileged", "theta", "qpos", "qvel", "vx", "cost", "nominal")


def test_the_policy_reads_no_privileged_field(monkeypatch):
    """Its input keys name no privileged entry, and scrambling the privileged channel (the true
    state and θ) leaves the belief's features — the policy's extra input — unchanged."""
    from epistrap.compose import compose_config
    from epistrap.envs import stressors
    from epistrap.policy.load import load_policy
    from epistrap.rl.torchrl_env import make_vector_env

    actor = load_policy("epistrap/assets/walker2d_belief_agent/checkpoint.pt", 17).actor
    keys = [str(k) for k in actor.in_keys]
    assert "observation" in keys
    assert not [k for k in keys if any(w in k for w in PRIVILEGED_WORDS)], keys

    cfg = compose_config("train", ["+stressor=combined", "+dynamics=mass1_5", "stressor.onset=5"])

    def features(scramble: bool):
        if scramble:
            real = stressors.PrivilegedChannel._fill

            def fill(self, obs, info):
                info = real(self, obs, info)
                p = info["privileged"]
                p["state"][:] = np.nan
                p["qpos"][:] = 1e6
                p["theta"] = {"mass": -1.0}
                return info

            monkeypatch.setattr(stressors.PrivilegedChannel, "_fill", fill)
        venv = make_vector_env(cfg.env, cfg.stressor, 2, inputs=("belief",), belief="walker2d")
        out = [venv.reset(seed=4)[0]]
        rng = np.random.default_rng(0)
        for _ in range(25):
            out.append(venv.step(rng.uniform(-1, 1, (2, 6)).astype(np.float32))[0])
        monkeypatch.undo()
        return np.stack(out)

    clean, scrambled = features(False), features(True)
    assert clean.shape[-1] > 17 and np.isfinite(clean).all()
    np.testing.assert_array_equal(clean, scrambled)


#: shipped families whose policy reads the belief's features (#21)
BELIEF_FAMILIES = ("belief_agent", "belief_finetune", "belief_rma", "belief_rma_zero")


@pytest.mark.parametrize("family", BELIEF_FAMILIES)
def test_every_shipped_belief_agent_reads_the_belief_and_no_true_theta(family):
    """Each shipped seed of a belief family: its config names the shipped belief and is no RMA
    teacher (a teacher's feature columns hold the true θ: training-only), its policy's input is
    the observation + the belief's feature columns, and no input key names a privileged field."""
    import torch

    from epistrap import paths
    from epistrap.policy.load import load_policy
    from epistrap.policy.networks import feature_width

    seeds = paths.family_seeds(family)
    assert seeds, f"{family} has no shipped seed"
    for seed in seeds:
        path, _ = paths.resolve_checkpoint(paths.agent_id(family, seed))
        ckpt = torch.load(path, weights_only=False)
        agent_cfg = ckpt["config"]["agent"]
        assert agent_cfg["belief_input"] == "walker2d" and not agent_cfg.get("belief_teacher")
        actor = load_policy(str(path), 17).actor
        keys = [str(k) for k in actor.in_keys]
        assert "observation" in keys
        assert not [k for k in keys if any(w in k for w in PRIVILEGED_WORDS)], (family, seed)
        width = 17 + (6 if agent_cfg.get("prev_action") else 0) + feature_width(agent_cfg)
        norm = actor.module[0].module[0]  # the policy's first module: RunningObsNorm
        assert ckpt["obs_dim"] == norm.mean.shape[-1] == width, (family, seed)


def _edit_checkpoint(tmp_path, belief_input: str):
    import torch

    ckpt = torch.load("epistrap/assets/walker2d_belief_agent/checkpoint.pt", weights_only=False)
    ckpt["config"]["agent"]["belief_input"] = belief_input
    path = tmp_path / "agent.pt"
    torch.save(ckpt, path)
    return path


@pytest.mark.parametrize("case", ["missing", "other_env"])
def test_a_belief_agent_whose_belief_is_missing_or_for_another_env_is_a_one_line_error(
    tmp_path, case
):
    import torch

    from epistrap.compose import compose_config
    from epistrap.evaluate import evaluate
    from epistrap.utils import EpistrapError

    if case == "missing":
        ref, match = str(tmp_path / "gone" / "belief.pt"), "reads agent.belief_input"
    else:
        belief = torch.load("epistrap/assets/walker2d_belief/belief.pt", weights_only=False)
        belief["spec"]["env_id"] = "Hopper-v5"
        ref, match = str(tmp_path / "hopper_belief.pt"), "was trained on Hopper-v5"
        torch.save(belief, ref)
    ckpt = _edit_checkpoint(tmp_path, ref)
    cfg = compose_config("evaluate", [f"checkpoint={ckpt}", "+stressor=combined", "episodes=1",
                                      "kappa=none", "progress=false"])  # fmt: skip
    with pytest.raises(EpistrapError, match=match) as err:
        evaluate(cfg, tmp_path / "eval")
    assert "\n" not in str(err.value) and ref in str(err.value)
    assert not (tmp_path / "eval" / "episodes.csv").exists()


def test_a_belief_agent_resumes_with_its_belief_input(tmp_path):
    """Resumed, the run keeps reading the belief (the policy's input width, the config key) and
    its log continues the interrupted one's frame column."""
    import pandas as pd
    import torch

    from epistrap.compose import compose_config
    from epistrap.train import train

    base = ["+randomize=grid_single", "agent.belief_input=walker2d", "agent.num_envs=2",
            "agent.rollout_len=64", "progress=false", "agent.collector=sync"]  # fmt: skip
    train(compose_config("train", [*base, "agent.total_frames=256"]), tmp_path / "run")
    first = torch.load(tmp_path / "run" / "checkpoint.pt", weights_only=False)
    resumed = [*base, "agent.total_frames=512", f"resume={tmp_path / 'run' / 'checkpoint.pt'}"]
    train(compose_config("train", resumed), tmp_path / "run")
    ckpt = torch.load(tmp_path / "run" / "checkpoint.pt", weights_only=False)
    assert ckpt["config"]["agent"]["belief_input"] == "walker2d"
    assert ckpt["obs_dim"] == first["obs_dim"] > 17 and ckpt["frames"] >= 512 > first["frames"]
    frames = pd.read_csv(tmp_path / "run" / "train_log.csv").frames.tolist()
    assert frames == sorted(frames) and len(set(frames)) == len(frames) and frames[-1] >= 512
