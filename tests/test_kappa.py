"""κ estimator (paper Sec. 2.2): formulas, batched ensemble, bootstrap, freezing, MSE dims,
persistence, validation. Small synthetic dynamics keep every test well under a second or two."""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch

from epistrap.config import KappaConfig
from epistrap.kappa import (
    BatchedEnsemble,
    DualEnsembleEstimator,
    FeatureHistory,
    KappaEstimator,
    buffer_features,
    episode_features,
    kappa,
    make_estimator,
    sigma_s,
    sigma_theta,
    validate_kappa_config,
)
from epistrap.utils import EpistrapError

torch.set_num_threads(1)
OBS, ACT = 4, 2
SMALL = dict(members=3, hidden=16, t_pre=80, epochs=15, batch_size=32, seed=0)


def episodes(n_eps=2, T=60, gain=1.0, seed=0, noise=0.01, offset=0.0):
    """Synthetic linear dynamics o' = 0.9 o + gain·a W + offset + noise·ε (offset: a changed θ)."""
    rng = np.random.default_rng(seed)
    W = np.random.default_rng(123).normal(0, 0.3, (ACT, OBS))
    obs_eps, act_eps = [], []
    for _ in range(n_eps):
        o = np.zeros((T + 1, OBS))
        a = rng.uniform(-1, 1, (T, ACT))
        for t in range(T):
            o[t + 1] = 0.9 * o[t] + gain * a[t] @ W + offset + noise * rng.normal(size=OBS)
        obs_eps.append(o)
        act_eps.append(a)
    return obs_eps, act_eps


def make(kind="ensemble", **over):
    cfg = KappaConfig(name=kind, **{**SMALL, **over})
    est = make_estimator(cfg, OBS, ACT)
    est.pretrain(*episodes())
    return est


def run(est, n_steps=30, gain=2.0, masked=(1,), delay=1, onset=10, seed=5):
    """Stream two envs through est; returns the stacked outputs."""
    (o1, o2), (a1, a2) = episodes(2, n_steps, gain=gain, seed=seed)
    est.reset(2)
    outs = []
    for t in range(n_steps):
        obs, act, nxt = (
            np.stack([o1[t], o2[t]]),
            np.stack([a1[t], a2[t]]),
            np.stack([o1[t + 1], o2[t + 1]]),
        )
        outs.append(
            est.step(
                obs,
                act,
                nxt,
                active=np.array([t >= onset, t >= onset]),
                masked_dims=list(masked),
                delay_steps=delay,
            )
        )
    return {k: np.stack([o[k] for o in outs]) for k in outs[0]}


# ------------------------------------------------------------------------- formulas
def test_sigma_theta_zscore_and_clip():
    assert sigma_theta(1.0 + 2 * 0.5, 1.0, 0.5, 5.0) == pytest.approx(2 / 5)
    assert sigma_theta(0.2, 1.0, 0.5, 5.0) == 0.0  # below the noise floor clips to 0
    assert sigma_theta(100.0, 1.0, 0.5, 5.0) == 1.0  # z > C clips to C
    np.testing.assert_allclose(
        sigma_theta(np.array([1.0, 1.5, 9.0]), 1.0, 0.5, 2.0), [0.0, 0.5, 1.0]
    )


def test_sigma_s_cross_term_walker_numbers():
    po = 1 / 17  # 1 masked joint angle of Walker2d's 17 dims, 1-step delay (paper Sec. 2.2)
    assert sigma_s(po, 1, 0.3, True) == pytest.approx(1 / 17 + 0.3 * (1 + 1 / 17))
    assert sigma_s(po, 1, 0.3, True) == pytest.approx(0.376, abs=5e-4)  # C4
    assert sigma_s(po, 0, 0.3, True) == pytest.approx(0.0588, abs=1e-4)  # C2
    assert sigma_s(0.0, 1, 0.3, True) == pytest.approx(0.300)  # C3
    assert sigma_s(0.5, 10, 0.3, True) == pytest.approx(0.5 + 1.0 * 1.5)  # delay clipped at 1
    np.testing.assert_allclose(
        sigma_s(po, 1, 0.3, np.array([False, True])), [0.0, 0.37647], atol=1e-5
    )  # onset
    assert kappa(0.2, 0.376) == pytest.approx(0.576)


# ------------------------------------------------------------------------- ensemble
def test_batched_ensemble_matches_per_member_loop():
    ens = BatchedEnsemble(5, 3, members=4, hidden=8, seed=1)
    with torch.no_grad():
        ens.in_mean.copy_(torch.arange(5.0))
        ens.in_std.fill_(2.0)
        ens.out_mean.fill_(0.5)
        ens.out_std.copy_(torch.tensor([1.0, 3.0, 0.1]))
    x = torch.randn(7, 5)
    y = ens.predict(x)
    assert y.shape == (4, 7, 3)
    xn = (x - ens.in_mean) / ens.in_std
    for m in range(4):  # reference: one plain MLP per member
        h = torch.nn.functional.silu(xn @ ens.w1[m] + ens.b1[m, 0])
        ref = (h @ ens.w2[m] + ens.b2[m, 0]) * ens.out_std + ens.out_mean
        torch.testing.assert_close(y[m], ref, rtol=1e-5, atol=1e-6)


def test_bootstrap_resamples_differ_and_make_members_differ():
    x, y = episode_features(*[e[0] for e in episodes(1, 80)])
    ens = BatchedEnsemble(x.shape[1], y.shape[1], members=3, hidden=8, seed=0)
    with torch.no_grad():  # identical initial weights: any diversity after fit comes from the data
        for p in ens.parameters():
            p.copy_(p[:1].expand_as(p))
    ens.fit(x, y, epochs=5, batch_size=16, seed=3)
    idx = ens.bootstrap_indices
    assert idx.shape == (3, len(x))
    # integer indices
    assert not torch.equal(idx[0], idx[1]) and not torch.equal(idx[1], idx[2])
    assert 0.5 < len(torch.unique(idx[0])) / len(x) < 0.8  # ≈ 1 − 1/e of rows per resample
    assert not torch.allclose(ens.w1[0], ens.w1[1]) and not torch.allclose(ens.w2[1], ens.w2[2])


# ------------------------------------------------------------------------ estimator
def test_mu0_sigma0_are_buffer_mse_stats_also_per_selection():
    est = make(noise_floor="in_bag")
    x, y = buffer_features(*episodes(), limit=SMALL["t_pre"])
    pred = est.ensemble.predict_normalised(x)
    yn = est.ensemble.normalise_targets(torch.as_tensor(y, dtype=torch.float32))
    err = ((pred - yn) ** 2).mean(0).double().numpy()  # [T_pre, d]
    assert est.mu0 == pytest.approx(err.sum(1).mean(), rel=1e-5)
    assert est.sigma0 == pytest.approx(err.sum(1).std(), rel=1e-4)
    w = np.array([1.0, 0.0, 1.0, 1.0])  # dim 1 masked: the buffer stats of the same selection
    assert w @ est.err_mean == pytest.approx((err @ w).mean(), rel=1e-5)
    assert np.sqrt(w @ est.err_cov @ w) == pytest.approx((err @ w).std(), rel=1e-4)


def test_oob_noise_floor_uses_only_members_that_did_not_train_on_a_transition():
    est = make()  # default noise_floor=oob
    x, y = buffer_features(*episodes(), limit=SMALL["t_pre"])
    pred = est.ensemble.predict_normalised(x).double().numpy()
    yn = est.ensemble.normalise_targets(torch.as_tensor(y, dtype=torch.float32)).double().numpy()
    idx = est.ensemble.bootstrap_indices.numpy()
    rows = []
    for i in range(len(x)):  # brute force, one transition at a time
        members = [m for m in range(idx.shape[0]) if i not in set(idx[m])]
        if members:
            rows.append(np.mean([((pred[m, i] - yn[i]) ** 2).sum() for m in members]))
    assert est.mu0 == pytest.approx(np.mean(rows), rel=1e-6)
    assert est.sigma0 == pytest.approx(np.std(rows), rel=1e-6)
    in_bag = make(noise_floor="in_bag")
    assert est.mu0 > in_bag.mu0  # held-out error exceeds the training error


def test_frozen_weights_bit_identical_after_steps():
    est = make()
    before = {k: v.clone() for k, v in est.ensemble.state_dict().items()}
    out = run(est, n_steps=40)
    assert all(not p.requires_grad for p in est.ensemble.parameters())
    for k, v in est.ensemble.state_dict().items():
        # exact: a frozen ensemble is never written (no optimiser step touches it)
        assert torch.equal(v, before[k]), k
    assert out["kappa"].shape == (40, 2)
    np.testing.assert_allclose(out["kappa"], out["sigma_theta"] + out["sigma_s"])
    assert np.all(out["sigma_s"][:10] == 0) and np.allclose(
        out["sigma_s"][10:], 1 / OBS + 0.3 * (1 + 1 / OBS)
    )


def test_dual_frozen_part_identical_online_part_learns():
    est = make("dual_ensemble", online_steps=2, online_lr=1e-2)
    frozen = {k: v.clone() for k, v in est.ensemble.state_dict().items()}
    online = {k: v.clone() for k, v in est.online.state_dict().items()}
    out = run(est, n_steps=40, gain=3.0)
    for k, v in est.ensemble.state_dict().items():
        # exact: the frozen part is never written; the online part must move (an inequality)
        assert torch.equal(v, frozen[k]), k
    assert any(not torch.equal(v, online[k]) for k, v in est.online.state_dict().items())
    assert est.buf_n == 2 * 30  # post-onset transitions of both envs
    assert (
        out["info_gain"].shape == (40, 2)
        and np.all(np.isfinite(out["info_gain"]))
        and np.all(out["info_gain"] >= 0)
    )


def test_mse_dims_observed_vs_all_differ_exactly_on_masked_dims():
    obs_est = make(mse_dims="observed")
    all_est = KappaEstimator.from_state_dict(
        {**obs_est.state_dict(), "config": {**dataclasses.asdict(obs_est.cfg), "mse_dims": "all"}}
    )
    masked = [1, 3]
    a, b = run(obs_est, masked=masked), run(all_est, masked=masked)
    # exact: same weights, same inputs, an all-ones selection in both: the same ops and shapes
    np.testing.assert_array_equal(a["mse"][:10], b["mse"][:10])  # pre-onset nothing is masked
    # reference: per-dim member-mean squared normalised error of the masked dims
    (o1, o2), (a1, a2) = episodes(2, 30, gain=2.0, seed=5)
    hist = FeatureHistory(2, OBS)
    diffs = []
    for t in range(30):
        x = hist.features(np.stack([o1[t], o2[t]]), np.stack([a1[t], a2[t]]))
        dy = torch.as_tensor(np.stack([o1[t + 1] - o1[t], o2[t + 1] - o2[t]]), dtype=torch.float32)
        err = (
            (obs_est.ensemble.predict_normalised(x) - obs_est.ensemble.normalise_targets(dy)) ** 2
        ).mean(0)
        diffs.append(err[:, masked].sum(1).double().numpy())
    np.testing.assert_allclose(
        b["mse"][10:] - a["mse"][10:], np.array(diffs)[10:], rtol=1e-5, atol=1e-6
    )


def test_all_dims_with_identity_normaliser_is_paper_formula():
    est = make(mse_dims="all")
    with torch.no_grad():
        est.ensemble.out_mean.zero_()
        est.ensemble.out_std.fill_(1.0)
    (o,), (a,) = episodes(1, 5, seed=9)
    est.reset(1)
    hist = FeatureHistory(1, OBS)
    for t in range(5):
        out = est.step(o[t][None], a[t][None], o[t + 1][None], active=True, masked_dims=[0])
        f = est.ensemble.predict(hist.features(o[t][None], a[t][None]))  # [M, 1, d], raw units
        ref = (
            ((f[:, 0].double().numpy() - (o[t + 1] - o[t])) ** 2).sum(1).mean()
        )  # Eq. MSE_ensemble
        assert out["mse"][0] == pytest.approx(ref, rel=1e-5)


@pytest.mark.parametrize("kind", ["ensemble", "dual_ensemble"])
def test_state_dict_round_trip_gives_identical_kappa(tmp_path, kind):
    est = make(kind)
    path = tmp_path / "kappa.pt"
    torch.save(est.state_dict(), path)
    again = KappaEstimator.from_state_dict(torch.load(path, weights_only=True))
    assert type(again) is type(est)
    a, b = run(est), run(again)
    for k in a:
        # exact: the same weights (round trip) on the same inputs and shapes, in one process
        np.testing.assert_array_equal(a[k], b[k])


def test_streaming_features_match_episode_features():
    (o,), (a,) = episodes(1, 12)
    x, y = episode_features(o, a)
    np.testing.assert_allclose(x[5, OBS : 2 * OBS], o[5] - 2 * o[4] + o[3])  # Eq. acc
    np.testing.assert_allclose(x[0, OBS : 2 * OBS], 0.0)  # t = 0: missing history := o_0
    np.testing.assert_allclose(y, o[1:] - o[:-1])
    hist = FeatureHistory(1, OBS)
    streamed = np.concatenate([hist.features(o[t][None], a[t][None]) for t in range(12)])
    np.testing.assert_allclose(streamed, x)


@pytest.mark.parametrize(
    "field,value",
    [
        ("members", 0),
        ("t_pre", 2),
        ("clip_c", 0.0),
        ("mse_dims", "bogus"),
        ("clip_c", -1.0),
        ("name", "gp"),
        ("sigma_theta", "bogus"),
    ],
)
def test_validation_errors_name_the_bad_value(field, value):
    cfg = KappaConfig(**{field: value})
    with pytest.raises(EpistrapError, match=f"kappa.{field}.*{value}"):
        validate_kappa_config(cfg)


def test_pretrain_needs_t_pre_transitions_and_step_needs_pretrain():
    est = KappaEstimator(KappaConfig(**{**SMALL, "t_pre": 500}), OBS, ACT)
    with pytest.raises(EpistrapError, match="t_pre=500"):
        est.pretrain(*episodes())
    with pytest.raises(EpistrapError, match="pretrain"):
        est.step(np.zeros(OBS), np.zeros(ACT), np.zeros(OBS), active=False)
    assert make_estimator(KappaConfig(name="none"), OBS, ACT) is None
    assert isinstance(make("dual_ensemble"), DualEnsembleEstimator)


def test_module_boundaries():
    root = Path(__file__).resolve().parents[1] / "epistrap"

    def imports(folder):
        for path in (root / folder).glob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.ImportFrom) and node.module:
                    yield path.name, node.module
                elif isinstance(node, ast.Import):
                    yield from ((path.name, a.name) for a in node.names)

    assert not [
        i
        for i in imports("kappa")
        if i[1].startswith(("epistrap.policy", "epistrap.rl", "torchrl"))
    ]
    assert not [i for i in imports("envs") if i[1].startswith("epistrap.kappa")]


def test_mask_active_drops_masked_dims_from_the_transition_into_onset():
    """(o_{onset-1}, a, o_onset): o_onset is already masked, so its masked dim must not score,
    while sigma_s (stressor in force at the step) is still 0."""
    est = make()
    rng = np.random.default_rng(3)
    obs, act = rng.normal(size=(1, OBS)), rng.normal(size=(1, ACT))
    nxt = obs + 0.01
    outs = []
    for value in (0.0, 50.0):  # masked dim of o_{t+1}: whatever it reads must not matter
        nxt_v = nxt.copy()
        nxt_v[0, 1] = value
        est.reset(1)
        outs.append(
            est.step(
                obs, act, nxt_v, np.array([False]), masked_dims=[1], mask_active=np.array([True])
            )
        )
    assert outs[0]["mse"][0] == pytest.approx(outs[1]["mse"][0])
    assert outs[0]["sigma_s"][0] == 0.0
    est.reset(1)
    without = est.step(
        obs, act, nxt_v, np.array([False]), masked_dims=[1]
    )  # default: mask follows active
    assert without["mse"][0] > outs[1]["mse"][0]


# ------------------------------------------------------------- σ_θ variants (kappa.sigma_theta)
def test_per_dim_score_of_each_variant_by_hand():
    from epistrap.kappa.estimator import per_dim_score

    mean = np.array([[[0.0]], [[2.0]]])  # two members, one transition, one dim
    var = np.array([[[1.0]], [[3.0]]])
    yn = np.array([[1.0]])  # μ̄ = 1, σ̄²_ale = 2, σ²_epi = 1
    assert per_dim_score(mean, var, yn, "paper")[0, 0] == pytest.approx(1.0)
    assert per_dim_score(mean, var, yn, "nll")[0, 0] == pytest.approx(0.5 * np.log(2 * np.pi * 3.0))
    assert per_dim_score(mean, var, yn, "epistemic")[0, 0] == pytest.approx(np.log(1.5))
    w = np.array([[[1.0]], [[0.0]]])  # only member 0: no disagreement, its own Gaussian
    assert per_dim_score(mean, var, yn, "nll", w)[0, 0] == pytest.approx(
        0.5 * (np.log(2 * np.pi) + 1.0)
    )


def stream_sigma_theta(est, eps):
    (o1, o2), (a1, a2) = eps
    est.reset(2)
    out = [
        est.step(
            np.stack([o1[t], o2[t]]),
            np.stack([a1[t], a2[t]]),
            np.stack([o1[t + 1], o2[t + 1]]),
            active=np.array([True, True]),
        )["sigma_theta"]
        for t in range(len(a1))
    ]
    return float(np.mean(out))


def test_nll_sigma_theta_is_near_zero_on_nominal_noise_and_rises_under_a_shifted_mean():
    cfg = KappaConfig(
        name="ensemble",
        sigma_theta="nll",
        members=3,
        hidden=32,
        t_pre=600,
        epochs=60,
        batch_size=64,
        seed=0,
    )
    est = make_estimator(cfg, OBS, ACT)
    est.pretrain(*episodes(6, 100, noise=0.2))
    assert est.ensemble.probabilistic
    nominal = stream_sigma_theta(est, episodes(2, 150, noise=0.2, seed=9))
    shifted = stream_sigma_theta(est, episodes(2, 150, noise=0.2, offset=0.3, seed=9))
    assert nominal < 0.1 < 0.5 < shifted


def test_epistemic_sigma_theta_ignores_the_outcome():
    est = make(sigma_theta="epistemic")
    a = run(est, gain=1.0)
    b = run(est, gain=1.0)
    # exact: the same estimator on the same inputs and shapes twice
    np.testing.assert_array_equal(a["sigma_theta"], b["sigma_theta"])
    x = est.history  # same inputs, a different next observation: epistemic σ_θ unchanged
    est.reset(1)
    (o,), (u,) = episodes(1, 5)
    s1 = est.step(o[0][None], u[0][None], o[1][None], active=np.array([True]))["sigma_theta"]
    est.reset(1)
    s2 = est.step(o[0][None], u[0][None], o[1][None] + 5.0, active=np.array([True]))["sigma_theta"]
    assert x is not None and s1 == pytest.approx(s2)


@pytest.mark.parametrize("variant", ["nll", "epistemic"])
def test_sigma_theta_variant_round_trips_through_saved_state(tmp_path, variant):
    est = make(sigma_theta=variant)
    torch.save(est.state_dict(), tmp_path / "k.pt")
    again = KappaEstimator.from_state_dict(torch.load(tmp_path / "k.pt", weights_only=True))
    assert again.cfg.sigma_theta == variant and again.ensemble.probabilistic
    a, b = run(est), run(again)
    for k in a:
        # exact: the same weights (round trip) on the same inputs and shapes, in one process
        np.testing.assert_array_equal(a[k], b[k])


def test_dual_ring_buffer_write_equals_a_row_by_row_ring():
    est = make("dual_ensemble", online_buffer=7)
    M = est.cfg.members
    gen_state = est._gen.get_state()
    x, y, w = torch.randn(10, est.in_dim), torch.randn(10, OBS), torch.ones(10, OBS)
    est.add_transitions(x[:4], y[:4], w[:4])
    est.add_transitions(x[4:], y[4:], w[4:])  # wraps around the 7-row ring
    g = torch.Generator()
    g.set_state(gen_state)
    ref_x, ref_m, pos = torch.zeros(7, est.in_dim), torch.zeros(7, M), 0
    for i in range(10):  # the obvious ring: one row at a time
        ref_x[pos], ref_m[pos] = (
            x[i],
            (torch.rand(M, generator=g) < est.cfg.online_mask_prob).float(),
        )
        pos = (pos + 1) % 7
    # exact: copies of the same rows and of the same generator's draws
    assert torch.equal(est.buf_x, ref_x) and torch.equal(est.buf_mask, ref_m)
    assert est.buf_pos == 10 % 7 and est.buf_n == 7
