"""Randomised-stressor training: the sampler's distribution, seeding, the env applying its draw,
the trainer recording it, and bad input."""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pandas as pd
import pytest
import torch
from omegaconf import OmegaConf

from epistrap.compose import compose_config
from epistrap.envs.randomize import StressorSampler, validate_randomize
from epistrap.utils import EpistrapError

warnings.filterwarnings("ignore")
TINY = [
    "agent.num_envs=2",
    "agent.rollout_len=32",
    "agent.seq_len=16",
    "agent.num_minibatches=2",
    "agent.epochs=2",
    "agent.total_frames=128",
    "agent.checkpoint_interval=64",
    "progress=false",
]


def cfg_of(*overrides, tiny=True):
    return compose_config("train", [*(TINY if tiny else []), *overrides])


@pytest.fixture(scope="module")
def single():
    return cfg_of("+randomize=single")


def draws(rcfg, env_cfg, n=600, seed=0):
    s = StressorSampler(rcfg, env_cfg, seed)
    return [s.sample(i % 4, i // 4) for i in range(n)]


def test_single_never_turns_both_halves_on_and_joint_does(single):
    got = draws(single.randomize, single.env)
    conds = pd.Series([d["condition"] for d in got]).value_counts(normalize=True)
    assert "C4" not in conds and set(conds.index) == {"C1", "C2", "C3"}
    assert all(abs(conds[c] - 1 / 3) < 0.08 for c in ("C1", "C2", "C3"))
    joint = cfg_of("+randomize=joint")
    jc = pd.Series([d["condition"] for d in draws(joint.randomize, joint.env)]).value_counts(
        normalize=True
    )
    assert set(jc.index) == {"C1", "C2", "C3", "C4"} and abs(jc["C4"] - 0.25) < 0.08


def test_sampled_parameters_stay_in_their_ranges_and_onset_is_sampled(single):
    got = draws(single.randomize, single.env, n=2000)
    seen = {}
    for d in got:
        assert 0 <= d["onset"] <= 300
        for p in d["observation"] + d["dynamics"]:
            seen.setdefault(p["kind"], []).append(
                p.get("n", p.get("std", p.get("steps", p.get("scale"))))
            )
    ranges = {
        "mask": (0, 3),
        "noise": (0.0, 0.1),
        "action_delay": (0, 3),
        "mass": (0.5, 2.0),
        "friction": (0.3, 1.5),
        "gear": (0.5, 1.0),
    }
    assert set(seen) == set(ranges)
    for kind, (lo, hi) in ranges.items():
        v = np.array(seen[kind])
        assert v.min() >= lo and v.max() <= hi and v.max() - v.min() > 0.6 * (hi - lo), kind
    assert set(seen["action_delay"]) == {0, 1, 2, 3} and all(
        float(x).is_integer() for x in seen["mask"]
    )
    assert len({d["onset"] for d in got}) > 150


def test_p_onset_zero_puts_that_share_of_onsets_at_zero_and_leaves_the_rest(single):
    """p_onset_zero=0.5: about half the episodes' stressors start at step 0; the others keep the
    uniform onset, and the halves drawn are those of the same seed without it."""
    base = draws(single.randomize, single.env, n=2000)
    rcfg = OmegaConf.merge(single.randomize, {"p_onset_zero": 0.5})
    got = draws(rcfg, single.env, n=2000)
    zero = np.array([d["onset"] == 0 for d in got])
    assert abs(zero.mean() - 0.5) < 0.05 and np.mean([d["onset"] == 0 for d in base]) < 0.02
    assert len({d["onset"] for d, z in zip(got, zero, strict=True) if not z}) > 150
    assert [d["condition"] for d in got] == [d["condition"] for d in base]
    all_zero = draws(OmegaConf.merge(single.randomize, {"p_onset_zero": 1.0}), single.env, n=200)
    assert {d["onset"] for d in all_zero} == {0}


def test_same_seed_same_samples_other_seed_other_samples(single):
    assert draws(single.randomize, single.env, seed=5) == draws(
        single.randomize, single.env, seed=5
    )
    assert draws(single.randomize, single.env, seed=5) != draws(
        single.randomize, single.env, seed=6
    )


def test_env_applies_its_draw_and_counts_played_episodes(single):
    """The TorchRL training env: each gym env's current stressor is the sampler's draw for the
    episodes it has finished so far, which is what the trainer records."""
    from epistrap.rl.torchrl_env import make_train_env

    agent_cfg = OmegaConf.merge(single.agent, {"num_envs": 3})
    env = make_train_env(single.env, None, agent_cfg, seed=0, randomize=(single.randomize, 11))
    td = env.rollout(400, break_when_any_done=False)
    dones = td["next", "done"].squeeze(-1).sum(1).tolist()
    sampler = StressorSampler(single.randomize, single.env, 11)
    gym_envs = env.base_env._env.envs
    for i, e in enumerate(gym_envs):
        inner = e.env  # StripPrivileged -> RandomizedStressorEnv
        assert inner.episode == dones[i] and inner.current == sampler.sample(i, dones[i])
    assert sum(dones) > 3
    keys = {k if isinstance(k, str) else "/".join(k) for k in td.keys(True, True)}
    assert not [k for k in keys if "privileged" in k or "theta" in k or "qpos" in k]


def test_randomized_env_restores_the_nominal_model_between_episodes(single):
    from epistrap.envs.make import make_base_env
    from epistrap.envs.randomize import RandomizedStressorEnv

    env_cfg = OmegaConf.merge(single.env, {"max_episode_steps": 1})  # every step ends an episode
    base = make_base_env(env_cfg)
    model = base.unwrapped.model
    mass0, fric0, gear0 = (
        model.body_mass.copy(),
        model.geom_friction.copy(),
        model.actuator_gear.copy(),
    )
    rcfg = OmegaConf.to_container(single.randomize)
    rcfg.update(p_observation=0.0, p_dynamics=1.0, onset=[0, 0])
    env = RandomizedStressorEnv(base, env_cfg, StressorSampler(rcfg, env_cfg, 0), 0)
    kinds = set()
    for ep in range(12):
        env.reset(seed=ep)
        # exact: the previous stack wrote its saved nominal arrays back
        assert np.array_equal(model.body_mass, mass0) and np.array_equal(model.geom_friction, fric0)
        assert np.array_equal(model.actuator_gear, gear0)
        p = env.current["dynamics"][0]
        kinds.add(p["kind"])
        _, _, _, truncated, info = env.step(np.zeros(6))
        assert truncated and env.episode == ep
        theta = info["privileged"]["theta"]
        if p["kind"] == "mass":
            assert np.isclose(theta["mass_torso"], mass0[1] * p["scale"])
        if p["kind"] == "friction":
            assert np.isclose(theta["friction_scale"], p["scale"])
    assert len(kinds) >= 3


def test_two_iteration_randomized_train_writes_train_episodes(tmp_path):
    from epistrap.train import train

    train(cfg_of("+randomize=single", "agent.rollout_len=64", "agent.total_frames=256"), tmp_path)
    eps = pd.read_csv(tmp_path / "train_episodes.csv")
    assert list(eps.columns)[:9] == [
        "frames",
        "env",
        "episode",
        "condition",
        "observation_stressor",
        "dynamics_stressor",
        "onset",
        "return",
        "length",
    ]
    assert len(eps) > 2 and eps.frames.is_monotonic_increasing and eps.frames.max() <= 256
    assert set(eps.condition) <= {"C1", "C2", "C3"}
    for _, g in eps.groupby("env"):
        assert g.episode.tolist() == list(range(len(g)))
    summary = pd.read_json(tmp_path / "summary.json", typ="series")
    assert summary["randomize"] == "single"


@pytest.mark.parametrize(
    "override, needle",
    [
        ("randomize.onset=[300,0]", "randomize.onset=[300, 0]"),
        ("randomize.p_observation=1.5", "randomize.p_observation=1.5"),
        ("randomize.p_onset_zero=-0.1", "randomize.p_onset_zero=-0.1"),
        ("randomize.p_dynamics=0.9", "p_observation + p_dynamics"),
        ("randomize.dynamics.0.kind=wobble", "randomize.dynamics.0.kind='wobble'"),
        (
            "randomize.dynamics.1.ranges.scale=[2.0,0.5]",
            "randomize.dynamics.1.ranges.scale=[2.0, 0.5]",
        ),
        ("randomize.observation.0.ranges.n=[0.0,9.0]", "has 6 joint-angle dims"),
        ("randomize.mode=sometimes", "randomize.mode='sometimes'"),
        ("randomize.dynamics.1.body=nope", "body='nope'"),
        ("+randomize.observation.1.ranges.stds=[0.0,0.1]", "ranges.stds: not a sampled parameter"),
    ],
)
def test_bad_randomize_values_are_one_line_errors(override, needle):
    cfg = cfg_of("+randomize=single", override)
    with pytest.raises(EpistrapError, match=needle.replace("[", r"\[").replace("+", r"\+")) as e:
        validate_randomize(cfg.randomize, cfg.env)
    assert "\n" not in str(e.value)


def test_cli_stressor_with_randomize_is_a_one_line_error_and_writes_nothing(tmp_path):
    run_dir = tmp_path / "run"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "epistrap.cli",
            "train",
            *TINY,
            "+randomize=single",
            "+stressor=combined",
            f"hydra.run.dir={run_dir}",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert (
        r.stderr.strip()
        .splitlines()[-1]
        .startswith("epistrap: error: +stressor=combined with +randomize=single")
    )
    assert not (run_dir / "checkpoint.pt").exists() and not (run_dir / "train_log.csv").exists()
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "epistrap.cli",
            "train",
            *TINY,
            "+randomize=single",
            "randomize.p_observation=-0.1",
            f"hydra.run.dir={run_dir}",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert r.returncode == 2 and "p_observation=-0.1" in r.stderr and "Traceback" not in r.stderr


def test_randomized_training_works_for_every_env_option():
    from epistrap.rl.torchrl_env import make_train_env

    for env_name in ("hopper", "halfcheetah", "ant"):
        cfg = cfg_of("+randomize=joint", f"env={env_name}")
        validate_randomize(cfg.randomize, cfg.env)
        env = make_train_env(
            cfg.env, None, OmegaConf.merge(cfg.agent, {"num_envs": 2}), randomize=(cfg.randomize, 0)
        )
        td = env.rollout(5, break_when_any_done=False)
        assert torch.isfinite(td["next", "observation"]).all()


def test_noise_draws_are_reproducible_across_redrawn_episodes(single):
    """Every episode rebuilds its noise wrapper; its RNG comes from (seed, env, episode)."""
    from epistrap.envs.make import make_base_env
    from epistrap.envs.randomize import RandomizedStressorEnv

    rcfg = OmegaConf.to_container(single.randomize)
    rcfg.update(
        p_observation=1.0,
        p_dynamics=0.0,
        onset=[0, 0],
        observation=[{"kind": "noise", "ranges": {"std": [0.05, 0.1]}}],
    )
    env_cfg = OmegaConf.merge(single.env, {"max_episode_steps": 5})

    def run():
        env = RandomizedStressorEnv(
            make_base_env(env_cfg), env_cfg, StressorSampler(rcfg, env_cfg, 3), 0
        )
        out = [env.reset(seed=0)[0]]
        for _ in range(12):  # three episodes of 5 steps, resets without a seed after the first
            obs, _, term, trunc, _ = env.step(np.zeros(6))
            out.append(obs)
            if term or trunc:
                out.append(env.reset()[0])
        return np.array(out)

    a, b = run(), run()
    # exact: the same seeds, env and steps twice in one process (one env, no batching)
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("name", ["train_episodes.csv", "train_episodes.csv.gz"])
def test_a_resume_carries_the_episodes_up_to_the_checkpoint_plain_or_gzipped(tmp_path, name):
    """A shipped agent or kept result has its train_episodes gzipped: a run resumed from its
    checkpoint still starts with the rows up to the checkpoint's frames, and none after."""
    from epistrap.rl.episodes import EpisodeRecorder

    pd.DataFrame({"frames": [64, 128, 192], "env": [0, 1, 0]}).to_csv(tmp_path / name, index=False)
    rec = EpisodeRecorder(OmegaConf.create({}), num_envs=2)
    rec.carry_from(str(tmp_path / "checkpoint.pt"), frames=128)
    assert [r["frames"] for r in rec.rows] == [64, 128]
    empty = EpisodeRecorder(OmegaConf.create({}), num_envs=2)
    empty.carry_from(str(tmp_path / "elsewhere" / "checkpoint.pt"), frames=128)
    assert empty.rows == []
