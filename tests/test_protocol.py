"""The agent protocol (docs/protocol.md) and its adapters: an SB3 PPO trained here for 1k steps
is evaluated through ``agent_source=sb3:...`` (agent column, κ cache per agent), its actions are
``model.predict(obs, deterministic=True)``; RecurrentPPO's LSTM restarts at episode starts;
VecNormalize statistics normalise; a Hopper model on Walker2d is a one-line error; TorchRL
modules (plain and recurrent) and Python callables run end to end; ``memory()`` absent -> the
epistemic-gap columns are NaN, present -> filled."""

from __future__ import annotations

import hashlib
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

from epistrap.compose import compose_config
from epistrap.evaluate import evaluate
from epistrap.policy.adapters import load_source
from epistrap.policy.protocol import EnvInfo
from epistrap.utils import EpistrapError

warnings.filterwarnings("ignore")
TINY = [
    "+stressor=combined",
    "stressor.onset=20",
    "episodes=1",
    "trace_episodes=1",
    "env.max_episode_steps=60",
    "kappa.t_pre=40",
    "kappa.epochs=10",
    "progress=false",
]
GAP = ["epistemic_gap_0_50", "epistemic_gap_50_200", "epistemic_gap_200_end"]


def walker() -> EnvInfo:
    env = gym.make("Walker2d-v5")
    return EnvInfo("Walker2d-v5", env.observation_space, env.action_space)


def observations(n: int, seed: int = 0) -> np.ndarray:
    env = gym.make("Walker2d-v5")
    return np.stack([env.reset(seed=seed + i)[0] for i in range(n)])


def run(tmp_path, *overrides):
    summary = evaluate(compose_config("evaluate", [*TINY, *overrides]), tmp_path)
    return summary, pd.read_csv(tmp_path / "episodes.csv"), pd.read_csv(tmp_path / "trace.csv")


def sha8(path) -> str:
    return hashlib.sha1(open(path, "rb").read()).hexdigest()[:8]


# ------------------------------------------------------------------ SB3 models, made here
@pytest.fixture(scope="module")
def sb3_models(tmp_path_factory):
    sb3 = pytest.importorskip("stable_baselines3")
    contrib = pytest.importorskip("sb3_contrib")
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    d = tmp_path_factory.mktemp("sb3")
    stressed = "epistrap/Walker2d-C4-v0"  # a registered id: mask:1 + action_delay:1 from t=50
    ppo = sb3.PPO("MlpPolicy", gym.make(stressed), n_steps=512, batch_size=128,
                  n_epochs=1, seed=0, device="cpu")  # fmt: skip
    ppo.learn(2048)
    ppo.save(d / "ppo.zip")
    rec = contrib.RecurrentPPO("MlpLstmPolicy", gym.make(stressed), n_steps=128,
                               batch_size=64, n_epochs=1, seed=0, device="cpu",
                               policy_kwargs={"lstm_hidden_size": 16})  # fmt: skip
    rec.learn(512)
    rec.save(d / "rec.zip")
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Walker2d-v5")]))
    norm = sb3.PPO("MlpPolicy", venv, n_steps=128, batch_size=64, n_epochs=1, seed=0,
                   device="cpu")  # fmt: skip
    norm.learn(128)
    (d / "norm").mkdir()
    norm.save(d / "norm" / "model.zip")
    venv.save(d / "norm" / "vecnormalize.pkl")
    sb3.PPO("MlpPolicy", gym.make("Hopper-v5"), n_steps=64, device="cpu").save(d / "hopper.zip")
    for name in ("SAC", "TD3"):
        algo = getattr(sb3, name)("MlpPolicy", gym.make("Walker2d-v5"), buffer_size=100)
        algo.save(d / f"{name}.zip")
    return d


def test_sb3_ppo_end_to_end_agent_column_and_kappa_cache_per_agent(sb3_models, tmp_path):
    zip_ = sb3_models / "ppo.zip"
    cache = f"kappa_cache={tmp_path / 'cache'}"
    s, eps, trace = run(tmp_path / "a", f"agent_source=sb3:{zip_}", cache)
    want = f"sb3-{sha8(zip_)}"
    assert s["agent"] == want and set(eps.agent) == {want} and set(trace.agent) == {want}
    assert s["agent_source"] == f"sb3:{zip_}" and s["checkpoint"] is None
    assert list(eps.condition) == ["C1", "C2", "C3", "C4"] and (eps.length > 0).all()
    assert eps[GAP].isna().all().all()  # PPO has no memory()
    assert s["timing"]["kappa_cache"] == "miss"
    again, _, _ = run(tmp_path / "b", f"agent_source=sb3:{zip_}", cache)
    assert again["timing"]["kappa_cache"] == "hit" and again["mu0"] == s["mu0"]
    other, _, _ = run(tmp_path / "c", f"agent_source=sb3:{sb3_models / 'rec.zip'}", cache)
    assert other["timing"]["kappa_cache"] == "miss"  # the key holds the agent's identity
    labelled, eps, _ = run(tmp_path / "d", f"agent_source=sb3:{zip_}", "agent_label=my_ppo")
    assert labelled["agent"] == "my_ppo" and set(eps.agent) == {"my_ppo"}


@pytest.mark.parametrize("name", ["ppo.zip", "SAC.zip", "TD3.zip"])
def test_sb3_actions_are_the_models_deterministic_predict(sb3_models, name):
    from stable_baselines3 import PPO, SAC, TD3

    model = {"ppo.zip": PPO, "SAC.zip": SAC, "TD3.zip": TD3}[name].load(sb3_models / name)
    agent = load_source(f"sb3:{sb3_models / name}", walker()).agent
    agent.reset(3)
    obs = observations(3)
    np.testing.assert_array_equal(agent.act(obs), model.predict(obs, deterministic=True)[0])
    assert agent.memory() is None


def test_recurrent_ppo_states_restart_at_episode_starts(sb3_models):
    from sb3_contrib import RecurrentPPO

    model = RecurrentPPO.load(sb3_models / "rec.zip")
    agent = load_source(f"sb3:{sb3_models / 'rec.zip'}", walker()).agent
    o = [observations(2, seed) + 0.3 * k for k, seed in enumerate((0, 10, 20))]
    agent.reset(2)
    agent.act(o[0])
    agent.act(o[1])
    assert agent.memory().shape == (2, 2 * 16)  # (h, c) of the actor LSTM
    agent.reset(np.array([True, False]))  # env 0 starts a new episode, env 1 goes on
    got = agent.act(o[2])
    state, start = None, np.ones(2, dtype=bool)
    for obs in o:
        ref, state = model.predict(obs, state=state, episode_start=start, deterministic=True)
        start = np.zeros(2, dtype=bool)
    fresh, _ = model.predict(o[2][:1], episode_start=np.ones(1, bool), deterministic=True)
    np.testing.assert_allclose(got[1], ref[1], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(got[0], fresh[0], rtol=1e-5, atol=1e-6)
    assert not np.allclose(got[0], ref[0], atol=1e-6)  # the carried state did matter


def test_vecnormalize_statistics_normalise_the_observations(sb3_models):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    zip_ = sb3_models / "norm" / "model.zip"
    model, obs = PPO.load(zip_), observations(2)
    venv = DummyVecEnv([lambda: gym.make("Walker2d-v5")])
    vn = VecNormalize.load(str(sb3_models / "norm" / "vecnormalize.pkl"), venv)
    want = model.predict(vn.normalize_obs(obs), deterministic=True)[0]
    for spec in (f"{zip_}", f"{zip_}+{sb3_models / 'norm' / 'vecnormalize.pkl'}"):
        loaded = load_source(f"sb3:{spec}", walker())
        loaded.agent.reset(2)
        np.testing.assert_array_equal(loaded.agent.act(obs), want)
        assert "vecnormalize.pkl" in loaded.source and loaded.cache_key.endswith(
            sha_full(sb3_models / "norm" / "vecnormalize.pkl")
        )
    raw = load_source(f"sb3:{zip_}+none", walker()).agent
    raw.reset(2)
    np.testing.assert_array_equal(raw.act(obs), model.predict(obs, deterministic=True)[0])
    assert not np.array_equal(want, raw.act(obs))


def sha_full(path) -> str:
    return hashlib.sha1(open(path, "rb").read()).hexdigest()


def test_a_model_for_other_spaces_is_a_one_line_error(sb3_models, tmp_path):
    with pytest.raises(EpistrapError) as e:
        run(tmp_path, f"agent_source=sb3:{sb3_models / 'hopper.zip'}")
    msg = str(e.value)
    assert "\n" not in msg and "(11,)" in msg and "(17,)" in msg and "(3,)" in msg, msg
    assert "(6,)" in msg and not (tmp_path / "episodes.csv").exists()
    with pytest.raises(EpistrapError, match="not a Stable-Baselines3 model zip"):
        load_source(f"sb3:{__file__}", walker())


def test_agent_source_with_checkpoint_or_unknown_kind_is_one_line(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "epistrap.cli", "evaluate", "agent_source=sb3:x.zip",
         "checkpoint=nominal", f"hydra.run.dir={tmp_path}", *TINY],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and lines[-1] == (
        "epistrap: error: agent_source=sb3:x.zip and checkpoint=nominal: give one of them"
    ), r.stderr
    with pytest.raises(EpistrapError, match="expected sb3:..., torchrl:..., callable:..."):
        run(tmp_path, "agent_source=onnx:x.onnx")
    with pytest.raises(EpistrapError, match="agent_source=checkpoint:nominal and checkpoint="):
        run(tmp_path, "agent_source=checkpoint:nominal", "checkpoint=robust_single")
    from epistrap.sweep import plan  # a multirun with both keys stops at planning, one line

    with pytest.raises(EpistrapError, match="give one of them .one axis"):
        plan(["sweep=tiny", "agent_source=sb3:a.zip,sb3:b.zip", "checkpoint=nominal"])


def test_multirun_sweeps_over_agent_sources_like_checkpoints(sb3_models, tmp_path):
    """SB3 PPO and RecurrentPPO beside a shipped agent on one sweep axis; one leaderboard."""
    import json

    sd, zips = tmp_path / "sweep", [sb3_models / "ppo.zip", sb3_models / "rec.zip"]
    sources = ["checkpoint:nominal", *(f"sb3:{z}" for z in zips)]
    r = subprocess.run(
        [sys.executable, "-m", "epistrap.cli", "multirun", "sweep=tiny", "+observation=mask1",
         "+dynamics=delay1", *TINY[1:], f"agent_source={','.join(sources)}",
         "kappa=dual_ensemble", f"hydra.sweep.dir={sd}", "hydra.launcher.n_jobs=1"],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    agents = [json.loads((sd / str(i) / "summary.json").read_text())["agent"] for i in (0, 1, 2)]
    assert agents == ["nominal", *(f"sb3-{sha8(z)}" for z in zips)]
    effects = pd.read_csv(sd / "analysis" / "interaction_effects.csv")
    assert sorted(effects.agent) == sorted(agents)  # one configuration per agent, not merged
    board = pd.read_csv(sd / "analysis" / "leaderboard.csv")
    assert sorted(board.agent) == sorted(agents) and (board.suite == "none").all()
    assert board[["R_C1", "L2", "L3", "L4", "S", "probe_did"]].notna().all().all()
    assert "## Leaderboard" in (sd / "analysis" / "summary.md").read_text()
    assert (sd / "analysis" / "leaderboard.png").stat().st_size > 1000


# ------------------------------------------------------------------ Python callables
class ZeroAgent:
    """Zero torques; counts its resets (a protocol agent without memory())."""

    def __init__(self, action_space):
        self.act_dim, self.resets, self.deterministic = action_space.shape[0], [], None

    def reset(self, n_envs_or_mask):
        self.resets.append(n_envs_or_mask)
        if np.ndim(n_envs_or_mask) == 0:
            self.n = int(n_envs_or_mask)

    def act(self, obs):
        assert obs.shape == (self.n, 17)
        return np.zeros((len(obs), self.act_dim))


class MemoryAgent(ZeroAgent):
    """Zero torques and a memory: a running mean of the observations it saw."""

    def reset(self, n_envs_or_mask):
        super().reset(n_envs_or_mask)
        self.h = np.zeros((self.n, 17))

    def act(self, obs):
        self.h = 0.9 * self.h + 0.1 * obs
        return super().act(obs)

    def memory(self):
        return self.h


def make_zero(action_space):
    return ZeroAgent(action_space)


def make_memory(observation_space, action_space):
    assert observation_space.shape == (17,)
    return MemoryAgent(action_space)


def make_bad():
    return object()


class WrongShape(ZeroAgent):
    def act(self, obs):
        return np.zeros((len(obs), 3))


def make_wrong_shape(action_space):
    return WrongShape(action_space)


@pytest.mark.parametrize(
    "source,match",
    [
        ("sb3:/nonexistent/model.zip", "model.zip"),
        ("callable:no_such_module_xyz:make", "no_such_module_xyz"),
        (
            f"callable:{__name__}:make_wrong_shape",
            "returned actions of shape (1, 3), expected (1, 6)",
        ),
    ],
    ids=["missing-zip", "not-importable", "wrong-action-shape"],
)
def test_bad_agent_sources_exit_2_with_one_line_and_write_nothing(tmp_path, source, match):
    import os

    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parent)}
    r = subprocess.run(
        [sys.executable, "-m", "epistrap.cli", "evaluate", f"agent_source={source}",
         f"hydra.run.dir={tmp_path / 'run'}", *TINY],
        capture_output=True, text=True, timeout=300, env=env,
    )  # fmt: skip
    lines = [ln for ln in r.stderr.splitlines() if ln.strip() and "[torchrl]" not in ln]
    assert r.returncode == 2, r.stderr
    assert lines[-1].startswith("epistrap: error:") and match in lines[-1], r.stderr
    assert "Traceback" not in r.stderr
    written = (
        {p.name for p in (tmp_path / "run").rglob("*")} if (tmp_path / "run").exists() else set()
    )
    assert not written & {"episodes.csv", "trace.csv", "summary.json"}, written


def test_callable_agent_end_to_end_and_memory_fills_the_gap(tmp_path):
    s, eps, trace = run(tmp_path / "zero", f"agent_source=callable:{__name__}:make_zero")
    assert s["agent"].startswith("callable-") and len(s["agent"]) == len("callable-") + 8
    assert set(eps.agent) == {s["agent"]} == set(trace.agent)
    assert eps[GAP].isna().all().all()  # no memory(): NaN
    s, eps, _ = run(tmp_path / "mem", f"agent_source=callable:{__name__}:make_memory",
                    "episodes=2", "+dynamics=mass1_5")  # fmt: skip
    assert eps["epistemic_gap_0_50"].notna().all()  # memory(): filled
    assert np.isfinite(s["epistemic_gap"]["0_50"])
    with pytest.raises(EpistrapError, match="not an agent"):
        run(tmp_path / "bad", f"agent_source=callable:{__name__}:make_bad")
    with pytest.raises(EpistrapError, match="has no nope"):
        run(tmp_path / "bad", f"agent_source=callable:{__name__}:nope")


def test_kappa_pretraining_rolls_out_the_agent_itself(tmp_path):
    from epistrap.kappa_pretrain import pretrain_kappa

    cfg = compose_config("evaluate", TINY)
    agent = make_zero(walker().action_space)
    pretrain_kappa(cfg.kappa, cfg.env, agent, 17, 6, 0)
    assert agent.resets and set(agent.resets) == {1}  # reset(1) at every episode start


# ------------------------------------------------------------------ TorchRL modules
def _torchrl_policy(recurrent: bool, obs_dim=17, act_dim=6):
    import torch
    from tensordict.nn import TensorDictModule, TensorDictSequential
    from torchrl.modules import LSTMModule

    torch.manual_seed(0)
    if not recurrent:
        return TensorDictModule(torch.nn.Linear(obs_dim, act_dim), ["observation"], ["action"])
    lstm = LSTMModule(input_size=obs_dim, hidden_size=8, in_key="observation", out_key="embed")
    head = TensorDictModule(torch.nn.Linear(8, act_dim), ["embed"], ["action"])
    return TensorDictSequential(lstm, head)


@pytest.mark.parametrize("recurrent", [False, True])
def test_torchrl_module_runs_with_its_primers(tmp_path, recurrent):
    import torch
    from tensordict import TensorDict

    policy = _torchrl_policy(recurrent)
    torch.save(policy, tmp_path / "policy.pt")
    s, eps, _ = run(tmp_path / "run", f"agent_source=torchrl:{tmp_path / 'policy.pt'}",
                    "episodes=2", "+dynamics=mass1_5")  # fmt: skip
    assert s["agent"] == f"torchrl-{sha8(tmp_path / 'policy.pt')}"
    assert eps["epistemic_gap_0_50"].notna().all() == recurrent  # memory() = the LSTM's state
    agent = load_source(f"torchrl:{tmp_path / 'policy.pt'}", walker()).agent
    agent.reset(2)
    obs = observations(2)
    got = agent.act(obs)
    if not recurrent:
        want = policy(TensorDict({"observation": torch.as_tensor(obs).float()}, [2]))["action"]
        np.testing.assert_allclose(got, want.detach().numpy(), rtol=1e-6)
        return
    assert agent.memory().shape == (2, 16)
    agent.act(obs)
    agent.reset(np.array([True, False]))
    again = agent.act(obs)
    np.testing.assert_allclose(again[0], got[0], rtol=1e-6)  # env 0 restarted from zeros
    assert not np.allclose(again[1], got[1])


def test_torchrl_module_for_other_spaces_is_a_one_line_error(tmp_path):
    import torch

    torch.save(_torchrl_policy(False, obs_dim=11, act_dim=3), tmp_path / "hopper.pt")
    with pytest.raises(EpistrapError) as e:
        load_source(f"torchrl:{tmp_path / 'hopper.pt'}", walker())
    assert "\n" not in str(e.value) and "(11,)" in str(e.value) and "(17,)" in str(e.value)
