"""evaluate / calibrate: paired seeds, kappa on every trace row, file contracts, bad input."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_dir

from epistrap.calibrate import calibrate
from epistrap.config import register_configs
from epistrap.envs import make_env
from epistrap.evaluate import episode_seed, evaluate
from epistrap.paths import conf_dir
from epistrap.train import train

warnings.filterwarnings("ignore")
register_configs()
TINY_EVAL = [
    "episodes=2",
    "trace_episodes=2",
    "env.max_episode_steps=80",
    "kappa.t_pre=30",
    "kappa.epochs=20",
    "progress=false",
]
EPISODES_COLS = [
    "configuration_id",
    "env",
    "observation_stressor",
    "dynamics_stressor",
    "seed",
    "condition",
    "episode",
    "return",
    "length",
    "fell",
    "kappa_mean_post_onset",
]
TRACE_COLS = [
    "condition",
    "episode",
    "t",
    "vx",
    "reward",
    "sigma_theta",
    "sigma_s",
    "kappa",
    "regime",
]


def _compose(name, overrides):
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        return compose(config_name=name, overrides=overrides)


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    d = tmp_path_factory.mktemp("ckpt")
    train(
        _compose(
            "train",
            [
                "agent.num_envs=2",
                "agent.rollout_len=32",
                "agent.seq_len=16",
                "agent.num_minibatches=2",
                "agent.epochs=1",
                "agent.total_frames=64",
                "progress=false",
            ],
        ),
        d,
    )
    return d / "checkpoint.pt"


@pytest.fixture(scope="module")
def evaluated(checkpoint, tmp_path_factory):
    d = tmp_path_factory.mktemp("eval")
    cfg = _compose(
        "evaluate",
        [f"checkpoint={checkpoint}", "+stressor=combined", "stressor.onset=20", *TINY_EVAL],
    )
    return evaluate(cfg, d), d


def test_files_follow_the_design_contract(evaluated):
    summary, d = evaluated
    eps, trace = pd.read_csv(d / "episodes.csv"), pd.read_csv(d / "trace.csv")
    assert set(EPISODES_COLS) <= set(eps.columns) and set(TRACE_COLS) <= set(trace.columns)
    assert sorted(eps.condition.unique()) == ["C1", "C2", "C3", "C4"] and len(eps) == 8
    saved = json.loads((d / "summary.json").read_text())
    assert (
        saved["status"] == "ok"
        and saved["onset"] == 20
        and saved["tau_low"] == 0.2
        and saved["tau_high"] == 0.5
    )
    # the versions the episodes depend on (another MuJoCo gives other episodes)
    from importlib.metadata import version

    assert saved["versions"]["mujoco"] == version("mujoco")
    assert set(saved["versions"]) >= {"mujoco", "gymnasium", "torch", "numpy"}
    assert (
        saved["observation_stressor"] == "mask:1" and saved["dynamics_stressor"] == "action_delay:1"
    )


def test_kappa_is_sigma_theta_plus_sigma_s_on_every_row(evaluated):
    _, d = evaluated
    trace = pd.read_csv(d / "trace.csv")
    np.testing.assert_allclose(trace.kappa, trace.sigma_theta + trace.sigma_s, atol=1e-12)
    assert trace.sigma_theta.between(0, 1).all()
    post, pre = trace[trace.t >= 20], trace[trace.t < 20]
    assert (pre.sigma_s == 0).all()
    expected = {"C1": 0.0, "C2": 1 / 17, "C3": 0.3, "C4": 1 / 17 + 0.3 * (1 + 1 / 17)}
    for cond, value in expected.items():
        np.testing.assert_allclose(post[post.condition == cond].sigma_s, value, atol=1e-12)
    assert set(trace.regime.unique()) <= {"low", "transition", "high"}
    assert round(expected["C2"], 4) == 0.0588 and round(expected["C4"], 3) == 0.376


def test_paired_episode_seeds_give_identical_initial_states():
    env_cfg = _compose("evaluate", []).env
    st = _compose("evaluate", ["+stressor=combined"]).stressor
    for e in range(2):
        starts = [
            make_env(env_cfg, st, c).reset(seed=episode_seed(0, e))[1]["privileged"]["qpos"]
            for c in ("C1", "C2", "C3", "C4")
        ]
        for s in starts[1:]:
            np.testing.assert_array_equal(starts[0], s)
    a = make_env(env_cfg, None).reset(seed=episode_seed(0, 0))[1]["privileged"]["qpos"]
    b = make_env(env_cfg, None).reset(seed=episode_seed(0, 1))[1]["privileged"]["qpos"]
    assert not np.array_equal(a, b)


def test_every_condition_before_onset_is_the_c1_episode(evaluated):
    """Same seed, same policy: the trace only diverges once the stressor starts (that it does
    diverge after onset:
    test_each_condition_runs_its_own_halves_and_diverges_from_c1_after_onset)."""
    _, d = evaluated
    trace = pd.read_csv(d / "trace.csv")
    c1 = trace[(trace.condition == "C1") & (trace.episode == 0) & (trace.t < 20)]
    for c in ("C2", "C3", "C4"):
        ck = trace[(trace.condition == c) & (trace.episode == 0) & (trace.t < 20)]
        assert len(ck) == len(c1) > 0
        np.testing.assert_array_equal(c1.vx.to_numpy(), ck.vx.to_numpy())


def test_checkpoint_from_other_env_is_a_one_line_error(checkpoint, tmp_path):
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "epistrap.cli",
            "evaluate",
            f"checkpoint={checkpoint}",
            "env=hopper",
            f"hydra.run.dir={tmp_path}",
            *TINY_EVAL,
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode != 0 and "Traceback" not in r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("epistrap: error:") and "obs dim 17" in last and "11" in last
    assert not (tmp_path / "episodes.csv").exists()


@pytest.mark.parametrize(
    "override, needle",
    [
        ("kappa.members=0", "members"),
        ("kappa.t_pre=2", "t_pre"),
        ("kappa.clip_c=0", "clip_c"),
        ("regime.tau_low=0.9", "tau_low"),
        ("conditions=[]", "conditions=[]"),
        ("seed=-1", "seed=-1"),
        ("regime.name=adaptve", "adaptve"),
    ],
)
def test_bad_kappa_and_regime_values(checkpoint, tmp_path, override, needle):
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "epistrap.cli",
            "evaluate",
            f"checkpoint={checkpoint}",
            f"hydra.run.dir={tmp_path}",
            *TINY_EVAL,
            override,
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert needle in r.stderr.strip().splitlines()[-1]


def test_calibrate_writes_a_regime_option_that_composes_back(checkpoint, tmp_path):
    cfg = _compose("calibrate", [f"checkpoint={checkpoint}", "stressor.onset=20", *TINY_EVAL])
    res = calibrate(cfg, tmp_path)
    r = res["result"]
    assert 0 < r["tau_low"] < r["tau_high"]
    trace = pd.read_csv(tmp_path / "trace.csv")
    c1 = trace[(trace.condition == "C1") & (trace.t >= 20)].kappa
    assert r["tau_low"] > np.quantile(c1, 0.95)
    assert set(res["table"].condition) == {"C1", "C2", "C3", "C4"}
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        from hydra import compose as c2

        back = c2(
            config_name="evaluate",
            overrides=["regime=calibrated", f"hydra.searchpath=[file://{tmp_path}]"],
        )
    assert back.regime.tau_low == pytest.approx(
        r["tau_low"]
    ) and back.regime.tau_high == pytest.approx(r["tau_high"])


def test_trace_csv_keeps_its_header_when_nothing_is_traced(checkpoint, tmp_path):
    cfg = _compose(
        "evaluate",
        [
            f"checkpoint={checkpoint}",
            "+stressor=combined",
            "stressor.onset=20",
            *TINY_EVAL,
            "trace_episodes=0",
        ],
    )
    evaluate(cfg, tmp_path)
    trace = pd.read_csv(tmp_path / "trace.csv")
    assert trace.empty and set(TRACE_COLS) <= set(trace.columns)


def test_shipped_reference_agent_is_the_default_checkpoint(tmp_path):
    from epistrap.paths import assets_dir, reference_checkpoint

    assert reference_checkpoint().is_file()
    cfg = _compose(
        "evaluate", ["+stressor=combined", "stressor.onset=20", *TINY_EVAL]
    )  # checkpoint: null
    summary = evaluate(cfg, tmp_path)
    assert (
        summary["checkpoint"] == str(reference_checkpoint())
        and summary["checkpoint_frames"] >= 3_000_000
    )
    agent_dir = assets_dir() / "walker2d_lstm_ppo"
    for name in ("train_log.csv", "summary.json", ".hydra/config.yaml", "regime/calibrated.yaml"):
        assert (agent_dir / name).is_file(), name
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        back = compose(
            config_name="evaluate",
            overrides=["regime=calibrated", f"hydra.searchpath=[file://{agent_dir}]"],
        )
    assert 0 < back.regime.tau_low < back.regime.tau_high


def test_agent_identity_in_every_file(evaluated, checkpoint, tmp_path):
    from epistrap.paths import checkpoint_id

    summary, d = evaluated
    eps, trace = pd.read_csv(d / "episodes.csv"), pd.read_csv(d / "trace.csv")
    want = checkpoint_id(checkpoint)
    assert want.startswith("ckpt-") and len(want) == 13
    assert summary["agent"] == want and set(eps.agent) == {want} and set(trace.agent) == {want}
    cfg = _compose(
        "evaluate",
        [
            "checkpoint=nominal",
            "+stressor=combined",
            "stressor.onset=20",
            *TINY_EVAL,
            "conditions=[C1]",
            "episodes=1",
        ],
    )
    assert evaluate(cfg, tmp_path)["agent"] == "nominal"


def test_unknown_agent_name_is_a_one_line_error_listing_the_shipped_names(tmp_path):
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "epistrap.cli",
            "evaluate",
            "checkpoint=robust_quadruple",
            f"hydra.run.dir={tmp_path}",
            *TINY_EVAL,
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert "robust_quadruple" in last and "nominal" in last
    assert not (tmp_path / "episodes.csv").exists()


def test_each_condition_runs_its_own_halves_and_diverges_from_c1_after_onset(tmp_path):
    """Through the evaluator's own files: C1..C4 share the pre-onset trajectory exactly, C3/C4
    (1-step action delay) leave it after onset, and C2 (masked angle) changes what the policy
    sees; a run that built every env as C1 would fail here."""
    cfg = _compose(
        "evaluate",
        [
            "checkpoint=nominal",
            "+stressor=combined",
            "stressor.onset=20",
            "episodes=1",
            "trace_episodes=1",
            "env.max_episode_steps=120",
            "kappa=none",
            "progress=false",
        ],
    )
    evaluate(cfg, tmp_path)
    tr = pd.read_csv(tmp_path / "trace.csv")
    vx = {c: g.sort_values("t").vx.to_numpy() for c, g in tr.groupby("condition")}
    n = min(len(v) for v in vx.values())
    for c in ("C2", "C3", "C4"):
        assert np.array_equal(vx[c][:20], vx["C1"][:20]), c  # identical before onset (paired seeds)
        assert not np.allclose(vx[c][21:n], vx["C1"][21:n]), c  # the stressor acts after onset


def test_stochastic_evaluation_pairs_the_action_noise_of_an_episode_across_conditions(tmp_path):
    """deterministic=false: C1..C4 of episode e draw the same action noise, so they are the same
    episode until the stressor starts; another episode seed gives another trajectory."""
    cfg = _compose(
        "evaluate",
        [
            "checkpoint=nominal",
            "+stressor=combined",
            "stressor.onset=20",
            "episodes=2",
            "trace_episodes=2",
            "env.max_episode_steps=40",
            "kappa=none",
            "progress=false",
            "deterministic=false",
        ],
    )
    evaluate(cfg, tmp_path)
    tr = pd.read_csv(tmp_path / "trace.csv")
    vx = {
        (c, e): g.sort_values("t").vx.to_numpy()
        for (c, e), g in tr.groupby(["condition", "episode"])
    }
    for e in (0, 1):
        for c in ("C2", "C3", "C4"):
            assert np.array_equal(vx[c, e][:20], vx["C1", e][:20]), (c, e)
    assert not np.allclose(vx["C1", 0][:20], vx["C1", 1][:20])
    greedy = _compose(
        "evaluate",
        [
            "checkpoint=nominal",
            "episodes=1",
            "trace_episodes=1",
            "env.max_episode_steps=40",
            "kappa=none",
            "progress=false",
        ],
    )
    evaluate(greedy, tmp_path / "greedy")
    g = pd.read_csv(tmp_path / "greedy" / "trace.csv").sort_values("t").vx.to_numpy()
    assert not np.allclose(g[5:20], vx["C1", 0][5:20])  # the noise is really sampled


@pytest.mark.parametrize("name", ["robust_single", "robust_joint", "adaptive"])
def test_shipped_robust_agents_load_by_name_with_their_files(name, tmp_path):
    from epistrap.paths import agent_dir, shipped_agents

    assert name in shipped_agents()
    d = agent_dir(name)
    for f in (
        "checkpoint.pt",
        "train_log.csv",
        "train_episodes.csv.gz",
        "summary.json",
        ".hydra/config.yaml",
        "regime/calibrated.yaml",
        "calibration.csv",
    ):
        assert (d / f).is_file(), f
    trained = json.loads((d / "summary.json").read_text())
    assert (
        trained["randomize"]
        == {"robust_single": "grid_single", "robust_joint": "mild_joint", "adaptive": "single"}[
            name
        ]
    )
    assert trained.get("trainer", "ppo") == ("maxinfo_ppo" if name == "adaptive" else "ppo")
    eps = pd.read_csv(d / "train_episodes.csv.gz")
    assert (
        eps.frames.max() <= json.loads((d / "summary.json").read_text())["frames"]
        and len(eps) > 1000
    )
    both = (eps.observation_stressor != "none") & (eps.dynamics_stressor != "none")
    assert both.any() == (name == "robust_joint")  # single mode never turns both halves on
    cfg = _compose(
        "evaluate",
        [
            f"checkpoint={name}",
            "+stressor=combined",
            "stressor.onset=20",
            "conditions=[C1,C3]",
            "episodes=1",
            "env.max_episode_steps=40",
            "kappa=none",
            "progress=false",
        ],
    )
    summary = evaluate(cfg, tmp_path)
    assert summary["agent"] == name and summary["checkpoint_frames"] >= 3_000_000


@pytest.mark.parametrize("deterministic", [True, False])
def test_kappa_pretrain_cache_is_exact_and_shared_across_stressors(
    checkpoint, tmp_path, deterministic
):
    """Jobs that differ only by stressor share one pre-trained κ; a hit changes nothing."""
    cache = tmp_path / "cache"
    base = [
        f"checkpoint={checkpoint}",
        "stressor.onset=20",
        f"deterministic={deterministic}",
        *TINY_EVAL,
    ]
    runs = {}
    for name, stressor, setting in (
        ("first", "combined", cache),
        ("other", "mass", cache),
        ("again", "combined", cache),
        ("off", "combined", "none"),
    ):
        d = tmp_path / name
        runs[name] = (
            evaluate(
                _compose("evaluate", [f"+stressor={stressor}", f"kappa_cache={setting}", *base]), d
            ),
            pd.read_csv(d / "episodes.csv"),
            pd.read_csv(d / "trace.csv"),
        )
    assert [runs[k][0]["timing"]["kappa_cache"] for k in ("first", "other", "again", "off")] == [
        "miss",
        "hit",
        "hit",
        "off",
    ]
    assert len(list(cache.glob("*.pt"))) == 1
    for name in ("again", "off"):
        assert (
            runs[name][0]["mu0"] == runs["first"][0]["mu0"]
            and runs[name][0]["sigma0"] == runs["first"][0]["sigma0"]
        )
        pd.testing.assert_frame_equal(runs[name][1], runs["first"][1])
        pd.testing.assert_frame_equal(runs[name][2], runs["first"][2])


def test_a_damaged_kappa_cache_entry_is_refitted(checkpoint, tmp_path):
    cache = tmp_path / "cache"
    cfg = _compose(
        "evaluate",
        [
            f"checkpoint={checkpoint}",
            "+stressor=combined",
            "stressor.onset=20",
            f"kappa_cache={cache}",
            *TINY_EVAL,
        ],
    )
    first = evaluate(cfg, tmp_path / "a")
    (entry,) = cache.glob("*.pt")
    entry.write_bytes(b"not a checkpoint")
    again = evaluate(cfg, tmp_path / "b")
    assert again["timing"]["kappa_cache"] == "miss" and again["mu0"] == first["mu0"]
    assert entry.stat().st_size > 100  # rewritten


def test_agent_label_names_the_agent_column_and_bad_labels_fail(checkpoint, tmp_path):
    cfg = _compose(
        "evaluate",
        [
            f"checkpoint={checkpoint}",
            "+stressor=combined",
            "stressor.onset=20",
            "agent_label=gru_robust",
            "conditions=[C1]",
            *TINY_EVAL,
        ],
    )
    s = evaluate(cfg, tmp_path / "a")
    assert s["agent"] == "gru_robust"
    assert set(pd.read_csv(tmp_path / "a" / "episodes.csv").agent) == {"gru_robust"}
    assert set(pd.read_csv(tmp_path / "a" / "trace.csv").agent) == {"gru_robust"}
    bad = _compose(
        "evaluate",
        [f"checkpoint={checkpoint}", "+stressor=combined", "agent_label='a b'", *TINY_EVAL],
    )
    with pytest.raises(Exception, match="agent_label"):
        evaluate(bad, tmp_path / "b")
    assert not (tmp_path / "b" / "episodes.csv").exists()


@pytest.mark.parametrize("amplitude", [0.0, 0.5])
def test_action_roughness_is_the_mean_squared_step_change_of_the_sent_actions(
    checkpoint, tmp_path, monkeypatch, amplitude
):
    """A policy that alternates +a, −a on every dim changes by 2a per step: roughness (2a)²."""

    class Alternating:
        def __init__(self, actor, n, *args, **kw):
            self.n, self.t, self.state = n, 0, {}

        def reset(self, envs=None):
            pass

        def act(self, obs):
            self.t += 1
            return np.full((self.n, 6), amplitude * (-1) ** self.t)

    import epistrap.policy.load as load

    # every runner of a loaded checkpoint (κ pre-training's rollouts and the evaluation itself)
    monkeypatch.setattr(load, "PolicyRunner", Alternating)
    cfg = _compose(
        "evaluate",
        [f"checkpoint={checkpoint}", "+stressor=combined", "stressor.onset=20", *TINY_EVAL],
    )
    evaluate(cfg, tmp_path)
    eps = pd.read_csv(tmp_path / "episodes.csv")
    assert (eps.length > 1).all()
    np.testing.assert_allclose(eps.action_roughness, (2 * amplitude) ** 2, rtol=1e-9)
