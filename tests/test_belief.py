"""The amortised factorised belief over θ (#20, epistrap/belief/, docs/belief.md): the heads'
likelihoods by hand, a belief that learns a toy θ identifiable from one transition, streaming
equal to batch, inputs without anything privileged, the metrics on hand-built posteriors and
traces, one-line errors (another env / obs size, bad names), and train-belief end to end."""

from __future__ import annotations

import ast
import inspect
import math
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from epistrap.belief import (
    Belief,
    Posterior,
    credible_coverage,
    epistemic_gap,
    measured_sigma_s_inputs,
    neg_log_q,
    sigma_theta_from_belief,
    summary_columns,
    time_to_identify,
)
from epistrap.belief import heads as H
from epistrap.belief.features import INPUT_FIELDS, FeatureSpec, FeatureState, episode_features
from epistrap.belief.fit import BeliefFitter
from epistrap.belief.model import BeliefNet, save_belief
from epistrap.belief.spec import check_heads, spec_from_prior
from epistrap.belief.toy import TOY_SPEC, toy_data
from epistrap.utils import EpistrapError

ROOT = Path(__file__).resolve().parents[1]
LOG_1_5 = math.log(1.5)
FIT = SimpleNamespace(
    val_frac=0.1,
    batch_episodes=32,
    chunk=10,
    epochs=40,
    lr=3e-3,
    lr_decay=True,
    weight_decay=0.0,
    max_grad_norm=1.0,
    eval_every=100,
    checkpoint_every=10_000,
)


# ------------------------------------------------------------------ heads by hand
def test_head_likelihoods_by_hand():
    t = torch.tensor
    assert H.gaussian_nll(t(1.0), t(0.0), t(0.0)).item() == pytest.approx(
        0.5 * math.log(2 * math.pi) + 0.5
    )
    assert H.gaussian_nll(t(1.0), t(0.0), t(math.log(2.0))).item() == pytest.approx(
        math.log(2.0) + 0.5 * math.log(2 * math.pi) + 0.125
    )
    logits = t([[0.0, math.log(3.0)]])
    assert H.categorical_nll(logits, t([1])).item() == pytest.approx(-math.log(0.75))
    assert H.categorical_nll(logits, t([0])).item() == pytest.approx(-math.log(0.25))
    assert H.bernoulli_nll(t([0.0]), t([1.0])).item() == pytest.approx(math.log(2.0))
    # two identical components = one Gaussian; far components: log of the weight
    mu, ls = t([[0.3, 0.3]]), t([[-1.0, -1.0]])
    one = H.gaussian_nll(t([0.1]), t([0.3]), t([-1.0]))
    assert H.mixture_nll(t([0.1]), t([[0.2, -0.4]]), mu, ls).item() == pytest.approx(one.item())
    w = t([[0.0, math.log(3.0)]])  # weights 1/4, 3/4
    far = H.mixture_nll(t([0.0]), w, t([[0.0, 50.0]]), t([[0.0, 0.0]]))
    assert far.item() == pytest.approx(0.5 * math.log(2 * math.pi) - math.log(0.25), rel=1e-5)


def _posterior(p_kind, delay=(0.02, 0.96, 0.02), mu=LOG_1_5, sigma=0.1, hidden=None):
    n = len(p_kind)
    kinds = ("nominal", "action_delay", "mass")
    return Posterior(
        dyn_kinds=kinds,
        obs_kinds=("none", "mask"),
        p_kind=np.asarray(p_kind, float),
        p_nominal=np.asarray(p_kind, float)[:, 0],
        delay_probs=np.tile(delay, (n, 1)),
        p_obs_kind=np.tile([0.5, 0.5], (n, 1)),
        p_hidden=np.asarray(hidden if hidden is not None else np.zeros((n, 3)), float),
        scale_w={"mass": np.ones((n, 1))},
        scale_mu={"mass": np.full((n, 1), mu)},
        scale_sigma={"mass": np.full((n, 1), sigma)},
        scale_mean={"mass": np.full(n, 1.5)},
        scale_std={"mass": np.full(n, 0.15)},
    )


def test_coverage_gap_and_nll_on_hand_built_posteriors():
    post = _posterior([[0, 0, 1], [0, 0, 1], [0, 1, 0], [0, 1, 0], [0, 1, 0], [0.95, 0.03, 0.02]])
    theta = [[0, 1.5], [0, 2.0], [2, 1], [1, 1], [3, 1], [0, 1]]
    # 1.5 inside N(log 1.5, 0.1); 2.0 is 2.9 sigma out; delay 2 in, 1 and 3 outside (2 % each);
    # the nominal row: both intervals hold nominal (P(nominal component) >= 0.95)
    assert credible_coverage(post, theta).tolist() == [1, 0, 1, 0, 0, 1]
    mean = np.array([[0, 1.5], [0, 1.5], [2, 1], [2, 1], [2, 1], [0.06, 1.01]])
    gap = epistemic_gap(post, theta, ranges=[3.0, 1.0])
    assert gap == pytest.approx((((mean - theta) / [3.0, 1.0]) ** 2).mean(1))
    assert np.isnan(epistemic_gap(post, np.zeros((6, 2)) + [0, 1])).all()  # nothing varies
    nll = neg_log_q(post, theta)
    assert nll[0] == pytest.approx(0.5 * math.log(2 * math.pi) + math.log(0.1))
    assert nll[2] == pytest.approx(-math.log(0.96))
    assert nll[5] == pytest.approx(-math.log(0.95))


def test_sigma_inputs_and_summary_columns():
    post = _posterior([[0.25, 0.5, 0.25]], hidden=[[0.9, 0.1, 0.5]])
    assert sigma_theta_from_belief(post) == pytest.approx([0.75])
    s = measured_sigma_s_inputs(post)
    assert s["masked_count"] == pytest.approx([1.5]) and s["po"] == pytest.approx([0.5])
    assert s["delay_steps"] == pytest.approx([0.5 * (0.02 + 2 * 0.96 + 3 * 0.02)])
    cols = summary_columns(post)
    assert cols["belief_kind"].tolist() == ["action_delay"]
    assert cols["belief_delay_mode"].tolist() == [2] and cols["belief_masked_max"] == [0.9]
    assert {
        "belief_p_nominal",
        "belief_mass_mean",
        "belief_mass_std",
        "belief_p_obs_mask",
        "belief_masked_expected",
        "belief_sigma_theta",
    } <= set(cols)
    assert all(len(v) == 1 for v in cols.values())


def test_time_to_identify_on_hand_built_traces():
    kinds = ["nominal"] * 5 + ["mass", "nominal", "mass", "mass", "mass"]
    assert time_to_identify(kinds, "mass", 5) == 2
    assert time_to_identify(kinds[:5] + ["mass"] * 5, "mass", 5) == 0
    assert np.isnan(time_to_identify(kinds[:-1] + ["gear"], "mass", 5))
    both = np.array([kinds, ["nominal"] * 10]).T
    out = time_to_identify(both, "mass", 5)
    assert out[0] == 2 and np.isnan(out[1])
    with pytest.raises(EpistrapError, match="true_kind='wind'"):
        time_to_identify(kinds, "wind", 5)


# ------------------------------------------------------------------ learning and streaming
@pytest.fixture(scope="module")
def toy_belief():
    torch.manual_seed(0)
    net = BeliefNet(TOY_SPEC, FeatureSpec(1, 1, action_lags=1), hidden=32)
    BeliefFitter(net, toy_data(256, 20, 0), FIT).run()
    return net


def test_a_belief_trained_for_seconds_finds_the_toy_theta(toy_belief):
    test = toy_data(64, 20, 123)
    b = Belief(toy_belief)
    b.reset(64)
    obs, act = test["obs"].reshape(64, 21, 1), test["act"].reshape(64, 21, 1)
    theta = test["theta"].reshape(64, 21, 1)
    prev, posts = np.zeros((64, 1)), []
    for t in range(21):
        posts.append(b.step(obs[:, t], prev))
        prev = act[:, t]
    truth = np.where(theta[:, -1, 0] == 2.0, "gear", "nominal")
    late = np.mean([(p.kind == truth).mean() for p in posts[5:]])
    assert late >= 0.9, late
    gear = truth == "gear"
    assert posts[-1].scale_mean["gear"][gear] == pytest.approx(2.0, abs=0.1)
    assert np.nanmean(epistemic_gap(posts[-1], theta[:, -1], ranges=[1.0])) < 0.05


def test_streaming_equals_the_batch_pass_and_reset_mask_restarts_one_env(toy_belief):
    data = toy_data(2, 12, 7)
    fs = toy_belief.fs
    obs, act = data["obs"].reshape(2, 13, 1), data["act"].reshape(2, 13, 1)
    st = FeatureState(fs, 2)
    stream = [st.step(obs[:, t], act[:, t - 1] if t else np.full((2, 1), 9.0)) for t in range(13)]
    batch = np.stack([episode_features(fs, obs[i], act[i]) for i in range(2)])
    np.testing.assert_array_equal(np.stack(stream, 1), batch)
    with torch.no_grad():
        outs, _ = toy_belief(torch.as_tensor(batch))
    b = Belief(toy_belief)
    b.reset(2)
    for t in range(13):
        p = b.step(obs[:, t], act[:, t - 1] if t else np.zeros((2, 1)))
    ref = torch.softmax(outs["dyn_kind"][:, -1], -1).numpy()
    np.testing.assert_allclose(p.p_kind, ref, atol=1e-5)
    b.reset(np.array([True, False]))
    fresh = Belief(toy_belief)
    fresh.reset(2)
    q, r = b.step(obs[:, 0], act[:, 0]), fresh.step(obs[:, 0], act[:, 0])
    np.testing.assert_allclose(q.p_kind[0], r.p_kind[0], atol=1e-6)
    assert not np.allclose(q.p_kind[1], r.p_kind[1], atol=1e-6)


def test_the_belief_reads_observation_and_previous_action_only():
    assert Belief.INPUTS == INPUT_FIELDS == ("observation", "prev_action")
    assert list(inspect.signature(Belief.step).parameters) == ["self", "obs", "prev_action"]
    from epistrap.belief import api, features, heads, model, posterior

    for mod in (api, features, heads, model, posterior):  # the inference path, as code
        for node in ast.walk(ast.parse(inspect.getsource(mod))):
            if isinstance(node, ast.Subscript) and isinstance(node.slice, ast.Constant):
                assert node.slice.value not in ("privileged", "theta", "state", "qpos"), mod
            assert not (isinstance(node, ast.Name) and node.id == "info"), mod.__name__


# ------------------------------------------------------------------ one-line errors
def test_a_checkpoint_for_another_env_or_obs_size_is_one_line(toy_belief, tmp_path):
    path = tmp_path / "belief.pt"
    save_belief(toy_belief, path, {})
    assert Belief.load(path, obs_dim=1, env_id="toy-1d").spec.obs_dim == 1
    with pytest.raises(EpistrapError) as e:
        Belief.load(path, obs_dim=17, env_id="Walker2d-v5")
    msg = str(e.value)
    assert "\n" not in msg and "toy-1d (obs dim 1)" in msg and "Walker2d-v5 has obs dim 17" in msg
    with pytest.raises(EpistrapError, match="not a shipped belief"):
        Belief.load("nope")
    (tmp_path / "junk.pt").write_bytes(b"junk")
    with pytest.raises(EpistrapError, match="unreadable"):
        Belief.load(tmp_path / "junk.pt")


def test_bad_head_and_kind_names_are_one_line_errors():
    with pytest.raises(EpistrapError, match="belief.heads contains 'nope'"):
        check_heads(["dyn_kind", "nope"])
    with pytest.raises(EpistrapError, match="'dyn_kind' is required"):
        check_heads(["delay"])
    env = {"gym_id": "Walker2d-v5"}
    for half, kind, needle in (
        ("dynamics", "wind", "unknown dynamics kind"),
        ("dynamics", "gravity", "positive scales only"),
        ("observation", "blur", "unknown observation kind"),
    ):
        prior = {half: [{"kind": kind, "ranges": {}}]}
        with pytest.raises(EpistrapError, match=needle):
            spec_from_prior(prior, env, 17, 6, ["dyn_kind", "delay", "scale", "obs_kind"], {})
    prior = {"dynamics": [{"kind": "mass", "ranges": {"scale": [1, 2]}}]}
    with pytest.raises(EpistrapError, match="lacks 'scale'"):
        spec_from_prior(prior, env, 17, 6, ["dyn_kind"], {})


def test_bad_config_values_are_one_line_errors():
    from epistrap.compose import compose_config
    from epistrap.rl.belief_train import check_config

    ok = "belief.policies=[{name: 'robust_single@1', weight: 1}, {name: random, weight: 1}]"
    check_config(compose_config("train_belief", [ok]))  # another shipped seed by NAME@SEED

    for args, needle in (
        (["belief=none"], "belief=none: nothing to train"),
        (["belief.policies=[{name: nope, weight: 1}]"], "belief.policies.0: 'nope'"),
        (["belief.policies=[{name: 'robust_single@99', weight: 1}]"], "'robust_single@99'"),
        (["belief.action_noise=[-0.1]"], "belief.action_noise"),
        (["belief.hidden=0"], "belief.hidden=0"),
        (["belief.name=mine", "ship=true"], "ship=true: belief.name='mine'"),
        (
            ["belief.prior.dynamics.0.kind=wind"],
            "belief.prior.dynamics.0.kind='wind': unknown dynamics",
        ),
    ):
        with pytest.raises(EpistrapError, match=needle) as e:
            check_config(compose_config("train_belief", args))
        assert "\n" not in str(e.value)


def test_cli_bad_name_exits_2_with_one_line_and_writes_nothing(tmp_path):
    run = tmp_path / "run"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "epistrap.cli",
            "train-belief",
            "belief.heads=[dyn_kind,nope]",
            f"hydra.run.dir={run}",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, r.stderr[-500:]
    assert "belief.heads contains 'nope'" in lines[0]
    assert not {"data.npz", "belief.pt", "train_state.pt"} & {p.name for p in run.glob("*")}


# ------------------------------------------------------------------ train-belief end to end
TINY = [
    "belief.data_steps=300",
    "belief.envs=2",
    "belief.policies=[{name: random, weight: 1}]",
    "belief.epochs=1",
    "belief.batch_episodes=4",
    "belief.chunk=20",
    "belief.hidden=16",
    "belief.eval_every=4",
    "belief.checkpoint_every=4",
    "belief.residuals=true",
    "belief.nominal_masks=true",
    "belief.nominal_epochs=2",
    "progress=false",
]


def test_train_belief_writes_resumes_and_ships(tmp_path, monkeypatch):
    import pandas as pd

    from epistrap.compose import compose_config
    from epistrap.rl import belief_train as T

    first = T.train_belief(compose_config("train_belief", TINY), tmp_path / "a")
    assert "selected_step" in first  # belief=walker2d ships the best validation step
    files = {p.name for p in (tmp_path / "a").iterdir()}
    assert {"data.npz", "train_state.pt", "belief_log.csv", "belief.pt", "summary.json"} <= files
    log = pd.read_csv(tmp_path / "a" / "belief_log.csv")
    assert {
        "step",
        "loss",
        "loss_dyn_kind",
        "loss_delay",
        "loss_scale_mass",
        "loss_hidden",
        "val_nll",
        "val_kind_acc",
        "val_obs_kind_acc",
    } <= set(log.columns)
    again = compose_config("train_belief", [*TINY, "belief.epochs=2", f"resume={tmp_path / 'a'}"])
    second = T.train_belief(again, tmp_path / "b")
    assert second["updates"] > first["updates"] and second["epochs"] == 2
    log2 = pd.read_csv(tmp_path / "b" / "belief_log.csv")
    pd.testing.assert_frame_equal(log2.iloc[: len(log) - 1], log.iloc[: len(log) - 1])
    with pytest.raises(EpistrapError, match="another belief model"):
        T.train_belief(
            compose_config("train_belief", [*TINY, "belief.hidden=8", f"resume={tmp_path / 'a'}"]),
            tmp_path / "c",
        )
    monkeypatch.setattr(T, "belief_dir", lambda name: tmp_path / "assets" / f"{name}_belief")
    T.ship_belief(tmp_path / "b", "walker2d")
    b = Belief.load(tmp_path / "assets" / "walker2d_belief", obs_dim=17, env_id="Walker2d-v5")
    b.reset(3)
    post = b.step(np.ones((3, 17)), np.zeros((3, 6)))
    assert post.p_kind.shape == (3, 5) and post.p_hidden.shape == (3, 17)


def test_the_shipped_belief_streams_on_walker2d_and_refuses_hopper():
    """The shipped nominal agent under the representative C4 (1 masked angle, 1-step delay) from
    step 5: the belief names the mask within 5 steps and the delay by 50."""
    from epistrap.belief.api import belief_dir
    from epistrap.compose import compose_config
    from epistrap.envs import make_env
    from epistrap.paths import reference_checkpoint
    from epistrap.policy.load import load_policy

    if not (belief_dir("walker2d") / "belief.pt").is_file():
        pytest.skip("no shipped belief in this install")
    with pytest.raises(EpistrapError, match="but env Hopper-v5 has obs dim 11"):
        Belief.load("walker2d", obs_dim=11, env_id="Hopper-v5")
    b = Belief.load("walker2d", obs_dim=17, env_id="Walker2d-v5")
    cfg = compose_config("evaluate", ["+stressor=combined", "stressor.onset=5"])
    env = make_env(cfg.env, cfg.stressor, "C4")
    runner = load_policy(reference_checkpoint("nominal"), 17).runner(1)
    obs, _ = env.reset(seed=0)
    b.reset(1)
    prev, cols = np.zeros((1, 6)), []
    for _ in range(56):
        cols.append(summary_columns(b.step(obs[None], prev)))
        prev = runner.act(obs[None])
        obs = env.step(prev[0])[0]
    assert cols[10]["belief_obs_kind"][0] == "mask" and cols[10]["belief_masked_max"][0] > 0.5
    assert cols[55]["belief_kind"][0] == "action_delay"


def test_nominal_innovations_zero_the_dims_that_read_zero():
    from epistrap.belief.nominal import NominalModel

    fs = FeatureSpec(3, 1, action_lags=2)
    model = NominalModel(fs, width=8, masks=True)
    obs = np.array([[0.5, 0.0, 1.0], [0.7, 0.0, 1.2], [0.9, 0.0, 1.1]], dtype=np.float32)
    x = torch.as_tensor(episode_features(fs, obs, np.ones((3, 1), np.float32)))
    r = model.residuals(x, torch.zeros(fs.dim), torch.ones(fs.dim)).reshape(3, 2, 3)
    assert (r[0] == 0).all()  # t = 0: no transition
    assert (r[1:, :, 1] == 0).all() and (r[1:, :, [0, 2]] != 0).all()


def test_a_belief_reading_agent_and_another_training_seed_can_be_behaviour_policies():
    """A shipped agent that reads the belief's features (and one named NAME@SEED) drives the
    belief's data collection as the evaluator runs it (the belief checked against the gym id)."""
    from epistrap.compose import compose_config
    from epistrap.rl.belief_data import collect
    from epistrap.rl.belief_train import check_config, make_spec, prior_of

    mix = "belief.policies=[{name: belief_agent, weight: 1}, {name: 'robust_single@1', weight: 1}]"
    cfg = compose_config("train_belief", [*TINY, mix, "belief.data_steps=200"])
    check_config(cfg)
    data = collect(cfg.belief, prior_of(cfg), cfg.env, make_spec(cfg), 0)
    assert len(data["obs"]) >= 200 and set(data["ep_policy"]) <= {"belief_agent", "robust_single@1"}
    assert np.isfinite(data["obs"]).all()
