"""kappa/estimator.py against formulas computed here: σ_θ, σ_s, κ (paper Eqs. sigma_theta,
sigma_s, kappa_approx), the per-dim scores of every σ_θ variant, the baseline statistics with
in-bag and out-of-bag members, the selection of dims, config checks and persistence (#13: the
tests the module's mutation score is measured with; a tiny ensemble, a few epochs)."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from epistrap.config import KappaConfig
from epistrap.kappa import estimator as ke
from epistrap.kappa.estimator import (
    KappaEstimator,
    make_estimator,
    per_dim_score,
    sigma_s,
    sigma_theta,
)
from epistrap.kappa.features import buffer_features
from epistrap.utils import EpistrapError

TINY = dict(name="ensemble", members=3, hidden=8, t_pre=40, epochs=3, batch_size=16)


def _episodes(n=2, T=30, d_o=3, d_a=2, seed=0):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(d_o, d_a))
    obs, act = [], []
    for _ in range(n):
        a = rng.uniform(-1, 1, (T, d_a))
        o = [rng.normal(size=d_o)]
        for t in range(T):
            o.append(o[-1] + 0.1 * A @ a[t] + 0.05 * rng.normal(size=d_o))
        obs.append(np.array(o))
        act.append(a)
    return obs, act


def _pretrained(**kw):
    est = KappaEstimator(KappaConfig(**{**TINY, **kw}), obs_dim=3, act_dim=2)
    est.pretrain(*_episodes())
    return est


# ------------------------------------------------------------------ formulas
def test_sigma_theta_clips_the_z_score_into_0_1():
    assert sigma_theta(3.0, 1.0, 0.5) == pytest.approx(4.0 / 5.0)
    assert sigma_theta(10.0, 1.0, 0.5) == 1.0  # z = 18 > C
    assert sigma_theta(0.2, 1.0, 0.5) == 0.0  # below the baseline
    assert sigma_theta(3.0, 1.0, 0.5, clip_c=10.0) == pytest.approx(0.4)
    assert (
        sigma_theta(3.0, 1.0, 0.0) == 0.0 and sigma_theta(3.0, 1.0, 1e-13) == 0.0
    )  # no baseline spread
    out = sigma_theta(
        np.array([1.0, 2.0, 9.0]), np.array([1.0, 1.0, 1.0]), np.array([1.0, 0.0, 2.0])
    )
    assert isinstance(out, np.ndarray) and out.tolist() == pytest.approx([0.0, 0.0, 0.8])
    assert isinstance(sigma_theta(1.0, 0.0, 1.0), float)


def test_sigma_s_and_kappa_by_hand():
    assert sigma_s(0.0, 0) == 0.0
    assert sigma_s(1 / 17, 0) == pytest.approx(1 / 17)
    assert sigma_s(0.0, 1) == pytest.approx(0.3)
    assert sigma_s(1 / 17, 1) == pytest.approx(1 / 17 + 0.3 * (1 + 1 / 17))  # 0.3765, paper's C4
    assert sigma_s(0.5, 5) == pytest.approx(0.5 + 1.0 * 1.5)  # c_τ τ clipped at 1
    assert sigma_s(0.0, 2, c_tau=0.1) == pytest.approx(0.2)
    assert sigma_s(0.5, 1, active=False) == 0.0
    out = sigma_s(np.array([0.5, 0.5]), np.array([1, 1]), active=np.array([True, False]))
    assert out.tolist() == pytest.approx([0.5 + 0.3 * 1.5, 0.0])
    assert ke.kappa(0.25, 0.5) == 0.75 and ke.kappa(
        np.array([0.1]), np.array([0.2])
    ).tolist() == pytest.approx([0.3])


def test_per_dim_score_of_every_variant_by_hand():
    mean = np.array([[[0.0, 1.0]], [[2.0, 1.0]]])  # [M=2, B=1, d=2]
    var = np.array([[[1.0, 0.5]], [[3.0, 0.5]]])
    yn = np.array([[1.5, 3.0]])
    assert per_dim_score(mean, var, yn, "paper").tolist() == [
        [1.25, 4.0]
    ]  # mean over members of (f - y)^2
    assert per_dim_score(mean, var, yn).tolist() == [[1.25, 4.0]]  # paper is the default
    mu, ale, epi = np.array([1.0, 1.0]), np.array([2.0, 0.5]), np.array([1.0, 0.0])
    total = ale + epi
    nll = 0.5 * (np.log(2 * np.pi * total) + (yn[0] - mu) ** 2 / total)
    np.testing.assert_allclose(per_dim_score(mean, var, yn, "nll")[0], nll)
    np.testing.assert_allclose(per_dim_score(mean, var, yn, "epistemic")[0], np.log1p(epi / ale))
    w = np.array([[[0.75]], [[0.25]]])  # member weights (out-of-bag)
    np.testing.assert_allclose(
        per_dim_score(mean, var, yn, "paper", w)[0], [0.75 * 2.25 + 0.25 * 0.25, 4.0]
    )
    mu_w = np.array([0.5, 1.0])
    epi_w = 0.75 * (mean[0, 0] - mu_w) ** 2 + 0.25 * (mean[1, 0] - mu_w) ** 2
    ale_w = 0.75 * var[0, 0] + 0.25 * var[1, 0]
    np.testing.assert_allclose(
        per_dim_score(mean, var, yn, "epistemic", w)[0], np.log1p(epi_w / ale_w)
    )
    tiny = per_dim_score(mean, np.zeros_like(var), yn, "epistemic")  # variance floor 1e-8
    np.testing.assert_allclose(tiny[0], np.log1p(np.array([1.0, 0.0]) / 1e-8))
    with pytest.raises(
        EpistrapError, match=r"kappa.sigma_theta must be one of paper\|nll\|epistemic, got 'mse'"
    ):
        per_dim_score(mean, var, yn, "mse")


# ------------------------------------------------------------------ config
def test_config_from_a_dict_an_omegaconf_node_or_itself():
    cfg = KappaConfig(name="ensemble", members=4)
    assert ke.as_kappa_config(cfg) is cfg
    assert ke.as_kappa_config({"name": "ensemble", "members": 4, "_target_": "x"}) == cfg
    assert ke.as_kappa_config(OmegaConf.create({"name": "ensemble", "members": 4})) == cfg
    with pytest.raises(EpistrapError, match="^kappa config must be a mapping, got list$"):
        ke.as_kappa_config([1])
    with pytest.raises(EpistrapError, match="^unknown kappa config key 'memebrs'$"):
        ke.as_kappa_config({"name": "ensemble", "memebrs": 4})


BAD = [
    ("name", "kalman", "kappa.name must be one of "),
    ("members", 0, "kappa.members (ensemble size M) must be >= 1, got 0"),
    ("hidden", 0, "kappa.hidden must be >= 1, got 0"),
    ("t_pre", 2, "kappa.t_pre must be >= 3 (acc_t needs two past steps), got 2"),
    ("clip_c", 0.0, "kappa.clip_c (clip ceiling C) must be > 0, got 0.0"),
    ("c_tau", -0.1, "kappa.c_tau must be >= 0, got -0.1"),
    ("sigma_theta", "mse", "kappa.sigma_theta must be one of paper|nll|epistemic, got 'mse'"),
    ("mse_dims", "some", "kappa.mse_dims must be one of observed|all, got 'some'"),
    ("noise_floor", "bag", "kappa.noise_floor must be one of oob|in_bag|holdout, got 'bag'"),
    ("holdout_frac", 0.0, "kappa.holdout_frac must be in (0, 1), got 0.0"),
    ("holdout_frac", 1.0, "kappa.holdout_frac must be in (0, 1), got 1.0"),
    ("standardise", "mad", "kappa.standardise must be one of moments|robust, got 'mad'"),
    ("epochs", 0, "kappa.epochs must be >= 1, got 0"),
    ("lr", 0.0, "kappa.lr must be > 0, got 0.0"),
    ("batch_size", 0, "kappa.batch_size must be >= 1, got 0"),
    ("online_lr", 0.0, "kappa.online_lr must be > 0, got 0.0"),
    ("online_steps", -1, "kappa.online_steps must be >= 0, got -1"),
    ("online_buffer", 0, "kappa.online_buffer must be >= 1, got 0"),
    ("online_mask_prob", 0.0, "kappa.online_mask_prob must be in (0, 1], got 0.0"),
    ("online_mask_prob", 1.5, "kappa.online_mask_prob must be in (0, 1], got 1.5"),
]


@pytest.mark.parametrize("field, value, message", BAD)
def test_each_bad_value_is_named(field, value, message):
    with pytest.raises(EpistrapError) as e:
        ke.validate_kappa_config({"name": "ensemble", field: value})
    assert str(e.value).startswith(message)
    if field == "name":
        from epistrap.kappa.registry import estimator_names

        assert (
            str(e.value) == f"kappa.name must be one of {'|'.join(estimator_names())}, got 'kalman'"
        )


def test_boundary_values_are_accepted():
    ok = ke.validate_kappa_config(
        dict(
            name="ensemble",
            members=1,
            hidden=1,
            t_pre=3,
            clip_c=1e-9,
            c_tau=0.0,
            epochs=1,
            lr=1e-9,
            batch_size=1,
            online_lr=1e-9,
            online_steps=0,
            online_buffer=1,
            online_mask_prob=1.0,
            mse_dims="all",
            noise_floor="in_bag",
            sigma_theta="epistemic",
        )
    )
    assert ok.members == 1 and ok.online_mask_prob == 1.0
    assert make_estimator({"name": "none"}, 3, 2) is None
    est = make_estimator({**TINY, "sigma_theta": "nll"}, 3, 2)
    assert type(est) is KappaEstimator and est.in_dim == 8 and est.ensemble.probabilistic
    assert not make_estimator(TINY, 3, 2).ensemble.probabilistic
    with pytest.raises(EpistrapError, match="kappa.members"):
        make_estimator({**TINY, "members": 0}, 3, 2)


# ------------------------------------------------------------------ pre-training
def _member_errors(est, x, y):
    mean, var = (t.double().numpy() for t in est.ensemble.predict_dist_normalised(x))
    yn = est.ensemble.normalise_targets(torch.as_tensor(y, dtype=torch.float32)).double().numpy()
    return mean, var, yn


@pytest.mark.parametrize("floor", ["in_bag", "oob"])
def test_baseline_statistics_by_hand(floor):
    est = _pretrained(noise_floor=floor)
    x, y = buffer_features(*_episodes(), limit=TINY["t_pre"])
    mean, var, yn = _member_errors(est, x, y)
    m, b = mean.shape[:2]
    if floor == "oob":
        inbag = np.zeros((m, b), bool)
        for k, idx in enumerate(est.ensemble.bootstrap_indices.numpy()):
            inbag[k, idx] = True
        keep = (~inbag).any(0)
        w = (~inbag / np.maximum((~inbag).sum(0), 1))[:, keep, None]
        mean, var, yn = mean[:, keep], var[:, keep], yn[keep]
    else:
        w = np.full((m, b, 1), 1.0 / m)
    err = (((mean - yn) ** 2) * w).sum(0)
    assert est.pretrained and est.mu0 == pytest.approx(err.sum(1).mean(), rel=1e-5)
    assert est.sigma0 == pytest.approx(err.sum(1).std(), rel=1e-5)
    np.testing.assert_allclose(est.err_mean, err.mean(0), rtol=1e-5)
    np.testing.assert_allclose(
        est.err_cov, np.cov(err, rowvar=False, bias=True), rtol=1e-4, atol=1e-9
    )
    resid = (mean * w).sum(0) - yn
    np.testing.assert_allclose(est.ale_var, np.maximum(resid.var(0), 1e-8), rtol=1e-4)
    np.testing.assert_allclose(
        est.err_buffer, err, rtol=1e-5, atol=1e-12
    )  # what robust standardises against
    assert est.summary() == {"mu0": est.mu0, "sigma0": est.sigma0, "standardise": "moments"}


def test_oob_and_in_bag_floors_differ_and_epistemic_uses_every_member():
    assert _pretrained(noise_floor="oob").mu0 != pytest.approx(
        _pretrained(noise_floor="in_bag").mu0, rel=1e-3
    )
    a, b = (
        _pretrained(sigma_theta="epistemic", noise_floor="oob"),
        _pretrained(sigma_theta="epistemic", noise_floor="in_bag"),
    )
    assert a.mu0 == pytest.approx(b.mu0, rel=1e-9)


def test_pretraining_needs_enough_transitions_of_the_right_width():
    est = KappaEstimator(KappaConfig(**TINY), obs_dim=3, act_dim=2)
    obs, act = _episodes(n=1, T=20)
    with pytest.raises(
        EpistrapError, match="^kappa pre-training needs t_pre=40 baseline transitions, got 20$"
    ):
        est.pretrain(obs, act)
    wide = KappaEstimator(KappaConfig(**TINY), obs_dim=3, act_dim=3)
    with pytest.raises(
        EpistrapError, match="^kappa pre-training data has feature width 8, expected 9$"
    ):
        wide.pretrain(*_episodes())
    info = KappaEstimator(KappaConfig(**TINY), obs_dim=3, act_dim=2).pretrain(*_episodes())
    assert info["n"] == 40 and np.isfinite(info["final_loss"])
    assert (
        set(info) == {"mu0", "sigma0", "n", "n_baseline", "final_loss"} and info["n_baseline"] == 40
    )
    with pytest.raises(
        EpistrapError, match=r"^kappa estimator used before pretrain\(\) or load_state_dict\(\)$"
    ):
        est.step(np.zeros((1, 3)), np.zeros((1, 2)), np.zeros((1, 3)), active=True)


# ------------------------------------------------------------------ selection and streaming
def test_masked_matrix_and_selection():
    est = _pretrained()
    assert est.masked_matrix(2, [0, 2]).tolist() == [[True, False, True]] * 2
    assert est.masked_matrix(1, []).tolist() == [[False, False, False]]
    per_env = np.array([[True, False, False], [False, False, False]])
    assert est.masked_matrix(2, per_env) is per_env
    with pytest.raises(
        EpistrapError, match=r"^masked-dims matrix has shape \(1, 3\), expected \(2, 3\)$"
    ):
        est.masked_matrix(2, per_env[:1])
    with pytest.raises(EpistrapError, match="^masked dim 3 out of range for obs_dim=3$"):
        est.masked_matrix(1, [3])
    with pytest.raises(EpistrapError, match="^masked dim -1 out of range"):
        est.masked_matrix(1, [-1])
    sel = est.selection(2, np.array([True, False]), [1])
    assert sel.tolist() == [
        [True, False, True],
        [True, True, True],
    ]  # masked dims leave only where active
    assert _pretrained(mse_dims="all").selection(2, np.array([True, True]), [1]).all()


def _stream(est, obs, act, **kw):
    est.reset(len(obs))
    return [est.step(obs[:, t], act[:, t], obs[:, t + 1], **kw) for t in range(act.shape[1])]


def test_step_scores_each_env_against_its_own_selection_by_hand():
    est = _pretrained()
    (o1, o2), (a1, a2) = _episodes(n=2, T=6, seed=3)
    obs, act = np.stack([o1, o2]), np.stack([a1, a2])
    masked = np.array([[False, True, False], [False, False, False]])
    outs = _stream(
        est,
        obs,
        act,
        active=np.array([True, True]),
        masked_dims=masked,
        delay_steps=np.array([0, 2]),
    )
    x, y = [], []
    for o, a in ((o1, a1), (o2, a2)):
        xi, yi = buffer_features([o], [a])
        x.append(xi)
        y.append(yi)
    for t, out in enumerate(outs):
        for i, sel in enumerate(([True, False, True], [True, True, True])):
            pred = (
                est.ensemble.predict_normalised(
                    torch.as_tensor(x[i][t : t + 1], dtype=torch.float32)
                )
                .double()
                .numpy()
            )
            yn = (
                y[i][t] - est.ensemble.out_mean.double().numpy()
            ) / est.ensemble.out_std.double().numpy()
            per_dim = ((pred[:, 0] - yn) ** 2).mean(0)
            w = np.array(sel, float)
            mse, mu0 = (per_dim * w).sum(), w @ est.err_mean
            s0 = np.sqrt(w @ est.err_cov @ w)
            assert out["mse"][i] == pytest.approx(mse, rel=1e-4)
            assert out["z_theta"][i] == pytest.approx((mse - mu0) / s0, rel=1e-4, abs=1e-6)
            assert out["sigma_theta"][i] == pytest.approx(
                np.clip((mse - mu0) / s0, 0, 5) / 5, abs=1e-6
            )
        assert out["sigma_s"].tolist() == pytest.approx([1 / 3, 0.6])  # PO 1/3 + 0; 0 + 0.3 * 2
        np.testing.assert_allclose(out["kappa"], out["sigma_theta"] + out["sigma_s"])


def test_step_inactive_envs_po_override_and_mask_timing():
    est = _pretrained()
    (o1,), (a1,) = _episodes(n=1, T=4, seed=5)
    obs, act = o1[None], a1[None]
    before = _stream(est, obs, act, active=False, masked_dims=[0], delay_steps=1)
    assert all(o["sigma_s"][0] == 0.0 for o in before)
    mask_early = _stream(est, obs, act, active=False, masked_dims=[0], mask_active=True)
    full = _stream(est, obs, act, active=False, masked_dims=[])
    assert mask_early[1]["mse"][0] < full[1]["mse"][0]  # the masked dim already left MSE_t
    dropped = _stream(est, obs, act, active=True, masked_dims=[], po=0.25)
    assert dropped[0]["sigma_s"][0] == pytest.approx(0.25)
    est.reset(2)
    with pytest.raises(EpistrapError, match="^kappa estimator was reset for 2 envs, got 1$"):
        est.step(obs[:, 0], act[:, 0], obs[:, 1], active=True)
    fresh = _pretrained()
    fresh.step(obs[:, 0], act[:, 0], obs[:, 1], active=True)  # no reset(): it resets itself
    assert fresh.history.n_envs == 1


def test_reset_env_restarts_one_history():
    est = _pretrained()
    (o1, o2), (a1, a2) = _episodes(n=2, T=5, seed=6)
    obs, act = np.stack([o1, o2]), np.stack([a1, a2])
    est.reset(2)
    for t in range(3):
        est.step(obs[:, t], act[:, t], obs[:, t + 1], active=True)
    est.reset_env(0)
    assert est.history.fresh.tolist() == [True, False]


# ------------------------------------------------------------------ persistence
def test_state_round_trip_and_clone_give_the_same_scores():
    est = _pretrained(sigma_theta="nll", noise_floor="in_bag")
    sd = est.state_dict()
    assert sd["kind"] == "ensemble" and sd["version"] == 1 and sd["config"]["sigma_theta"] == "nll"
    assert (sd["obs_dim"], sd["act_dim"]) == (3, 2)
    back = KappaEstimator.from_state_dict(sd)
    twin = est.clone()
    assert back.cfg == est.cfg and twin is not est
    (o1,), (a1,) = _episodes(n=1, T=5, seed=7)
    ref = _stream(est, o1[None], a1[None], active=True)
    for other in (back, twin):
        got = _stream(other, o1[None], a1[None], active=True)
        for r, g in zip(ref, got, strict=False):
            for k in ("mse", "sigma_theta", "kappa", "z_theta"):
                np.testing.assert_allclose(g[k], r[k], rtol=1e-6)
        assert other.mu0 == est.mu0 and other.sigma0 == est.sigma0
        # exact: copied by state_dict / clone, not recomputed
        np.testing.assert_array_equal(other.ale_var, est.ale_var)
        np.testing.assert_array_equal(other.err_cov, est.err_cov)
        assert not any(p.requires_grad for p in other.ensemble.parameters())
    wrong = KappaEstimator(KappaConfig(**TINY), obs_dim=4, act_dim=2)
    with pytest.raises(
        EpistrapError, match=r"^kappa state is for obs_dim=3, act_dim=2; this estimator has 4, 2$"
    ):
        wrong.load_state_dict(sd)


def test_from_state_dict_dispatches_on_the_saved_kind():
    from epistrap.kappa.dual import DualEnsembleEstimator

    dual = DualEnsembleEstimator(
        KappaConfig(**{**TINY, "name": "dual_ensemble"}), obs_dim=3, act_dim=2
    )
    dual.pretrain(*_episodes())
    back = KappaEstimator.from_state_dict(dual.state_dict())
    assert type(back) is DualEnsembleEstimator


def test_robust_standardisation_is_the_median_and_mad_of_the_selected_buffer_scores():
    est = _pretrained(standardise="robust", sigma_theta="nll")
    buf = (
        est.err_buffer
    )  # its contents are checked against the members in test_baseline_statistics_by_hand
    assert buf.shape[1] == 3 and len(buf) > 20
    (o1, o2), (a1, a2) = _episodes(n=2, T=4, seed=8)
    obs, act = np.stack([o1, o2]), np.stack([a1, a2])
    masked = np.array([[False, True, False], [False, False, False]])
    outs = _stream(est, obs, act, active=np.array([True, True]), masked_dims=masked)
    for i, cols in enumerate(([0, 2], [0, 1, 2])):
        scores = buf[:, cols].sum(1)
        med = np.median(scores)
        mad = 1.4826 * np.median(np.abs(scores - med))
        for out in outs:
            z = (out["mse"][i] - med) / mad
            assert out["z_theta"][i] == pytest.approx(z, rel=1e-6, abs=1e-9)
            assert out["sigma_theta"][i] == pytest.approx(np.clip(z, 0, 5) / 5, abs=1e-9)
    moments = _pretrained(standardise="moments", sigma_theta="nll")
    assert not np.allclose(  # the same transitions and masks, standardised by mean/std instead
        _stream(moments, obs, act, active=np.array([True, True]), masked_dims=masked)[0]["z_theta"],
        outs[0]["z_theta"],
    )
    back = KappaEstimator.from_state_dict(
        est.state_dict()
    )  # the buffer scores travel with the state
    assert back.cfg.standardise == "robust"
    # exact: the buffer travels in the state dict
    np.testing.assert_array_equal(back.err_buffer, buf)
    np.testing.assert_allclose(
        _stream(back, obs, act, active=np.array([True, True]), masked_dims=masked)[-1]["z_theta"],
        outs[-1]["z_theta"],
    )


def test_robust_standardisation_refuses_a_state_without_buffer_scores():
    est = _pretrained(standardise="robust")
    sd = est.state_dict()
    del sd["err_buffer"]  # a state written before the option existed
    old = KappaEstimator.from_state_dict(sd)
    with pytest.raises(
        EpistrapError,
        match=r"^kappa.standardise=robust needs the buffer scores of pre-training "
        r"\(this state was saved without them: pre-train again\)$",
    ):
        old.step(np.zeros((1, 3)), np.zeros((1, 2)), np.zeros((1, 3)), active=True)


@pytest.mark.parametrize("variant", ["paper", "epistemic"])
def test_holdout_floor_fits_the_first_rows_and_measures_the_baseline_on_the_rest(variant):
    est = KappaEstimator(
        KappaConfig(
            **{**TINY, "noise_floor": "holdout", "holdout_frac": 0.25, "sigma_theta": variant}
        ),
        obs_dim=3,
        act_dim=2,
    )
    info = est.pretrain(*_episodes())
    assert info["n"] == 40 and info["n_baseline"] == 10
    assert est.ensemble.bootstrap_indices.shape == (3, 30)  # members saw only the first 30 rows
    x, y = buffer_features(*_episodes(), limit=40)
    mean, var, yn = _member_errors(est, x[30:], y[30:])
    err = per_dim_score(mean, var, yn, variant)  # every member, uniform weights
    np.testing.assert_allclose(est.err_buffer, err, rtol=1e-5, atol=1e-12)
    assert est.mu0 == pytest.approx(err.sum(1).mean(), rel=1e-5)
    assert est.sigma0 == pytest.approx(err.sum(1).std(), rel=1e-5)
    np.testing.assert_allclose(est.err_mean, err.mean(0), rtol=1e-5)


def test_holdout_that_leaves_nothing_to_fit_is_a_one_line_error():
    est = KappaEstimator(
        KappaConfig(**{**TINY, "t_pre": 3, "noise_floor": "holdout", "holdout_frac": 0.9}), 3, 2
    )
    with pytest.raises(
        EpistrapError, match="^kappa.holdout_frac=0.9 leaves no transitions to fit of t_pre=3$"
    ):
        est.pretrain(*_episodes())


def test_pretraining_fits_the_ensemble_as_configured():
    """The estimator's fit equals a BatchedEnsemble built and fitted here with the config's
    seed, epochs, lr, weight decay and batch size (seed 3: not the default)."""
    from epistrap.kappa.ensemble import BatchedEnsemble

    cfg = KappaConfig(**{**TINY, "seed": 3, "batch_size": 8})
    est = KappaEstimator(cfg, obs_dim=3, act_dim=2)
    info = est.pretrain(*_episodes())
    x, y = buffer_features(*_episodes(), limit=cfg.t_pre)
    ref = BatchedEnsemble(8, 3, cfg.members, cfg.hidden, 3)
    losses = ref.fit(x, y, cfg.epochs, cfg.lr, cfg.weight_decay, 8, 3)
    # integer indices
    assert torch.equal(est.ensemble.bootstrap_indices, ref.bootstrap_indices)
    for k, v in ref.state_dict().items():
        torch.testing.assert_close(est.ensemble.state_dict()[k], v)
    assert info["final_loss"] == pytest.approx(losses[-1]) and losses[-1] != losses[-2]


def test_sigma_0_below_one_and_zero_by_hand():
    est = _pretrained()
    est.err_mean, est.err_cov = (
        np.array([0.1, 0.2, 0.3]),
        np.diag([0.01, 0.04, 0.09]),
    )  # σ0² = 0.14 for all dims
    (o1,), (a1,) = _episodes(n=1, T=3, seed=9)
    out = _stream(est, o1[None], a1[None], active=True)[-1]
    z = (out["mse"][0] - 0.6) / np.sqrt(0.14)
    assert out["z_theta"][0] == pytest.approx(z) and out["sigma_theta"][0] == pytest.approx(
        np.clip(z, 0, 5) / 5
    )
    est.err_cov = np.zeros((3, 3))  # no spread: σ_θ and z are 0, not inf
    out = _stream(est, o1[None], a1[None], active=True)[-1]
    assert out["z_theta"][0] == 0.0 and out["sigma_theta"][0] == 0.0


def test_nll_variant_streams_the_nll_of_the_observed_change():
    est = _pretrained(sigma_theta="nll")
    (o1,), (a1,) = _episodes(n=1, T=4, seed=10)
    outs = _stream(est, o1[None], a1[None], active=True)
    x, y = buffer_features([o1], [a1])
    mean, var, yn = _member_errors(est, x, y)
    nll = per_dim_score(mean, var, yn, "nll").sum(1)
    assert [o["mse"][0] for o in outs] == pytest.approx(nll.tolist(), rel=1e-5)


def test_robust_standardisation_with_every_dim_selected():
    est = _pretrained(standardise="robust", mse_dims="all")
    (o1,), (a1,) = _episodes(n=1, T=3, seed=11)
    out = _stream(est, o1[None], a1[None], active=True, masked_dims=[1])[-1]
    scores = est.err_buffer.sum(1)
    med = np.median(scores)
    assert out["z_theta"][0] == pytest.approx(
        (out["mse"][0] - med) / (1.4826 * np.median(np.abs(scores - med)))
    )


def test_holdout_size_boundaries():
    small = KappaEstimator(
        KappaConfig(**{**TINY, "noise_floor": "holdout", "holdout_frac": 0.01}), 3, 2
    )
    assert small.pretrain(*_episodes())["n_baseline"] == 1  # at least one held-out transition
    tiny = KappaEstimator(
        KappaConfig(**{**TINY, "t_pre": 4, "noise_floor": "holdout", "holdout_frac": 0.75}), 3, 2
    )
    assert tiny.pretrain(*_episodes())["n_baseline"] == 3  # one transition left to fit is enough


def test_the_configured_clip_ceiling_reaches_the_stream():
    est = _pretrained(clip_c=10.0)
    est.err_mean, est.err_cov = (
        np.zeros(3),
        np.diag([1e-6, 1e-6, 1e-6]),
    )  # any real error is a huge z
    (o1,), (a1,) = _episodes(n=1, T=3, seed=12)
    out = _stream(est, o1[None], a1[None], active=True)[-1]
    z = out["z_theta"][0]
    assert z > 10 and out["sigma_theta"][0] == 1.0
    est.err_cov = (
        np.diag([1.0, 1.0, 1.0]) * (out["mse"][0] / 7.0) ** 2 / 3
    )  # z = 7: inside C = 10, above C = 5
    out = _stream(est, o1[None], a1[None], active=True)[-1]
    assert out["z_theta"][0] == pytest.approx(7.0) and out["sigma_theta"][0] == pytest.approx(0.7)
