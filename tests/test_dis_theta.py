"""DIS on θ (epistrap/belief/predictive.py, epistrap/regime/dis_theta.py): posterior samples,
the BALD-style score, the θ-conditioned model's fit, and regime=adaptive_theta end to end."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import torch

from epistrap.belief.posterior import Posterior
from epistrap.belief.predictive import (
    HISTORY,
    ThetaModel,
    expected_information,
    fit,
    nll,
    sample_theta,
    theta_features,
    transitions,
)

warnings.filterwarnings("ignore")
KINDS = ("nominal", "action_delay", "mass", "friction", "gear")


def _post(p_kind, n=1, mass_mu=0.4054651081081644, sigma=0.01):  # log 1.5
    scale = {k: np.tile([[1.0]], (n, 1)) for k in KINDS[2:]}
    mu = {k: np.full((n, 1), mass_mu if k == "mass" else 0.0) for k in KINDS[2:]}
    sd = {k: np.full((n, 1), sigma) for k in KINDS[2:]}
    return Posterior(
        dyn_kinds=KINDS, obs_kinds=("none",), p_kind=np.tile(p_kind, (n, 1)),
        p_nominal=np.full(n, p_kind[0]), delay_probs=np.tile([[0.0, 1.0, 0.0]], (n, 1)),
        p_obs_kind=np.ones((n, 1)), p_hidden=np.zeros((n, 17)), scale_w=scale, scale_mu=mu,
        scale_sigma=sd,
    )  # fmt: skip


def test_posterior_samples_follow_the_kind_and_its_parameter():
    rng = np.random.default_rng(0)
    mass = sample_theta(_post([0, 0, 1, 0, 0]), 200, rng)[0]
    assert np.allclose(mass[:, [0, 2, 3]], [0, 1, 1]) and abs(np.median(mass[:, 1]) - 1.5) < 0.02
    delay = sample_theta(_post([0, 1, 0, 0, 0]), 50, rng)[0]
    assert (delay[:, 0] == 2).all() and np.allclose(delay[:, 1:], 1.0)  # P(delay = 2) = 1
    mixed = sample_theta(_post([0.5, 0, 0.5, 0, 0]), 4000, rng)[0]
    assert abs((mixed[:, 1] > 1.2).mean() - 0.5) < 0.05


def test_information_is_zero_without_disagreement_and_grows_with_it():
    model = ThetaModel(17, 6, 7).eval()
    obs, lags = np.zeros((1, 17), np.float32), np.zeros((1, HISTORY * 6), np.float32)
    same = np.tile([[0.0, 1.5, 1.0, 1.0]], (1, 8, 1))
    spread = same.copy()
    spread[0, :, 1] = np.linspace(0.5, 2.5, 8)
    visible = np.ones((1, 17))
    assert expected_information(model, obs, lags, same, visible, 3)[0] == pytest.approx(0.0)
    assert expected_information(model, obs, lags, spread, visible, 3)[0] > 0.0
    assert expected_information(model, obs, lags, spread, 0 * visible, 3)[0] == 0.0


def test_the_model_learns_what_theta_does_to_the_next_observation():
    rng = np.random.default_rng(1)
    n_ep, length = 40, 50
    obs, act, theta = [], [], []
    for e in range(n_ep):
        scale = 0.5 + e % 4 * 0.5  # a "gear": o_{t+1} = o_t + scale · a_t (first dims)
        o = np.zeros(17, np.float32)
        for _ in range(length):
            a = rng.uniform(-1, 1, 6).astype(np.float32)
            obs.append(o.copy())
            act.append(a)
            theta.append([0.0, 1.0, 1.0, scale])
            o = o.copy()
            o[:6] += scale * a + 0.01 * rng.standard_normal(6)
    data = {
        "obs": np.array(obs, np.float32), "act": np.array(act, np.float32),
        "theta": np.array(theta, np.float32), "obs_kind": np.zeros(len(obs), np.int8),
        "ep_start": np.arange(n_ep) * length, "ep_len": np.full(n_ep, length),
    }  # fmt: skip
    model, _ = fit(data, 3, epochs=20, batch=64)
    x, y = transitions(data, 3)
    wrong = x.copy()
    wrong[:, -7:] = theta_features(np.array([[0.0, 1.0, 1.0, 1.0]]), 3)
    with torch.no_grad():
        right_nll = float(nll(model, torch.as_tensor(x), torch.as_tensor(y)))
        wrong_nll = float(nll(model, torch.as_tensor(wrong), torch.as_tensor(y)))
    assert right_nll < wrong_nll - 0.5, (right_nll, wrong_nll)


def test_adaptive_theta_needs_the_belief_and_acts_when_it_is_unsure(tmp_path):
    from epistrap.compose import compose_config
    from epistrap.evaluate import evaluate
    from epistrap.utils import EpistrapError

    base = ["+stressor=combined", "+dynamics=mass1_5", "regime=adaptive_theta", "kappa=ensemble",
            "episodes=1", "env.max_episode_steps=80", "progress=false", "trace_episodes=1",
            "stressor.onset=20", "kappa.t_pre=40", "kappa.epochs=10"]  # fmt: skip
    with pytest.raises(EpistrapError, match="add belief=walker2d"):
        evaluate(compose_config("evaluate", base), tmp_path / "no_belief")
    summary = evaluate(compose_config("evaluate", [*base, "belief=walker2d"]), tmp_path / "ok")
    import pandas as pd

    tr = pd.read_csv(tmp_path / "ok" / "trace.csv")
    unsure = 1.0 - tr["belief_kind_prob"] > 0.2
    assert tr["dis"].astype(bool).sum() > 0  # DIS acted ...
    # ... only where the belief read at that step was unsure (the trace's belief is q_t)
    assert not (tr["dis"].astype(bool) & ~unsure).any()
    assert set(summary["R"]) == {"C1", "C2", "C3", "C4"}
    # the ensemble-scored DIS with the belief's trigger: the same "only where unsure"
    mixed = [*base, "belief=walker2d", "regime=adaptive", "regime.dis_trigger=belief",
             "kappa=dual_ensemble"]  # fmt: skip
    evaluate(compose_config("evaluate", mixed), tmp_path / "mixed")
    tr = pd.read_csv(tmp_path / "mixed" / "trace.csv")
    dis, unsure = tr["dis"].astype(bool), 1.0 - tr["belief_kind_prob"] > 0.2
    assert dis.sum() > 0 and not (dis & ~unsure).any()


def test_dis_min_gain_acts_only_where_probing_reveals_more(tmp_path):
    """regime.dis_min_gain (the second design): with a gain no candidate reaches DIS never
    replaces an action, so the episodes are the passive regime's; a small one acts less often
    than the first design, and still only where the belief was unsure."""
    import pandas as pd

    from epistrap.compose import compose_config
    from epistrap.evaluate import evaluate

    base = ["+stressor=combined", "+dynamics=mass1_5", "kappa=ensemble", "belief=walker2d",
            "episodes=1", "env.max_episode_steps=80", "progress=false", "trace_episodes=1",
            "stressor.onset=20", "kappa.t_pre=40", "kappa.epochs=10",
            "probe_candidates=0"]  # fmt: skip
    theta = "regime=adaptive_theta"
    runs = {}
    variants = {"passive": ["regime=passive"], "never": [theta, "regime.dis_min_gain=1e9"],
                "first": [theta], "gain": [theta, "regime.dis_min_gain=0.01"]}  # fmt: skip
    for name, extra in variants.items():
        evaluate(compose_config("evaluate", [*base, *extra]), tmp_path / name)
        runs[name] = pd.read_csv(tmp_path / name / "trace.csv")
    assert not runs["never"]["dis"].astype(bool).any()
    pd.testing.assert_series_equal(runs["never"]["reward"], runs["passive"]["reward"])
    first, gain = runs["first"]["dis"].astype(bool), runs["gain"]["dis"].astype(bool)
    assert 0 < gain.sum() < first.sum()
    assert not (gain & ~(1.0 - runs["gain"]["belief_kind_prob"] > 0.2)).any()


def test_dis_on_theta_draws_per_row_so_paired_episodes_stay_paired():
    """Row 0 is sure of nominal dynamics for 3 steps, then unsure; whether row 1 probes in the
    meantime must not change what row 0 executes (its own generator, drawn only when on)."""
    from omegaconf import OmegaConf

    from epistrap.config import RegimeConfig
    from epistrap.regime.dis_theta import DISTheta

    theta = {"name": "adaptive", "dis_score": "theta", "dis_trigger": "belief"}
    cfg = OmegaConf.merge(OmegaConf.structured(RegimeConfig), theta)
    sure, unsure = [1.0, 0, 0, 0, 0], [0.5, 0, 0.5, 0, 0]

    def run(other_first):
        dis = DISTheta(cfg, -np.ones(6), np.ones(6), 0, 3, 6, seeds=[5, 6])
        rng, out = np.random.default_rng(1), []
        for t in range(6):
            post = _post(sure, n=2)
            post.p_kind = np.array([sure if t < 3 else unsure, other_first if t < 3 else sure])
            obs, act = rng.standard_normal((2, 17)), rng.uniform(-0.5, 0.5, (2, 6))
            a, on = dis.choose(obs, act, post, np.zeros(2, int), np.ones(2, bool))
            out.append((a[0], bool(on[0]), bool(on[1]), act[0]))
        return out

    quiet, busy = run(sure), run(unsure)
    assert [o[1] for o in quiet] == [False] * 3 + [True] * 3 == [o[1] for o in busy]
    assert not any(o[2] for o in quiet) and all(o[2] for o in busy[:3])
    for (a, *_), (b, *_) in zip(quiet, busy, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-6)
    assert any(not np.allclose(a, policy) for a, _, _, policy in quiet[3:])  # DIS did act


def test_a_negative_dis_min_gain_is_a_one_line_error():
    from omegaconf import OmegaConf

    from epistrap.regime.dis_theta import validate_dis
    from epistrap.utils import EpistrapError

    cfg = OmegaConf.create({"dis_score": "theta", "dis_trigger": "belief", "dis_min_gain": -0.1})
    with pytest.raises(EpistrapError, match="regime.dis_min_gain=-0.1: must be >= 0"):
        validate_dis(cfg, True)
