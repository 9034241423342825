"""Independent expectations: numbers recomputed here by another route (by hand, scipy), so a
formula quietly replaced by a constant, a narrower interval or a no-op fails."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from epistrap.analysis.stats import anova_interaction_p, bootstrap_mean_ci, sign_flip_pvalue
from epistrap.config import KappaConfig
from epistrap.kappa import KappaEstimator


def _toy_episodes(rng, n_eps=3, T=60, obs_dim=3, act_dim=2, gain=0.1):
    """Linear toy dynamics o' = o + gain * A a + noise."""
    A = rng.normal(size=(obs_dim, act_dim))
    obs_eps, act_eps = [], []
    for _ in range(n_eps):
        o = [rng.normal(size=obs_dim)]
        acts = rng.uniform(-1, 1, size=(T, act_dim))
        for a in acts:
            o.append(o[-1] + gain * A @ a + 0.01 * rng.normal(size=obs_dim))
        obs_eps.append(np.array(o))
        act_eps.append(acts)
    return obs_eps, act_eps, A


def test_sigma_theta_is_the_clipped_z_score_of_the_member_mean_squared_error_by_hand():
    rng = np.random.default_rng(0)
    obs_eps, act_eps, A = _toy_episodes(rng)
    cfg = KappaConfig(
        name="ensemble",
        members=3,
        hidden=16,
        t_pre=150,
        epochs=30,
        mse_dims="all",
        noise_floor="in_bag",
        clip_c=5.0,
        c_tau=0.3,
    )
    est = KappaEstimator(cfg, obs_dim=3, act_dim=2)
    est.pretrain(obs_eps, act_eps)
    ens = est.ensemble

    def features(o_prev2, o_prev, o, a):  # [o_t; acc_t; a_t], acc_t = o_t - 2 o_{t-1} + o_{t-2}
        return np.concatenate([o, o - 2 * o_prev + o_prev2, a])

    def mse(x, dy):  # (1/M) Σ_m Σ_j ((f_mj - Δo_j) / s_j)^2 in normalised target units
        import torch

        pred = (
            ens.predict_normalised(torch.as_tensor(x[None], dtype=torch.float32))
            .double()
            .numpy()[:, 0]
        )
        y = (dy - ens.out_mean.double().numpy()) / ens.out_std.double().numpy()
        return float(((pred - y) ** 2).sum(1).mean())

    # μ0, σ0 from the buffer: the first t_pre transitions, each scored by every member (in_bag)
    from epistrap.kappa.features import buffer_features

    xb, yb = buffer_features(obs_eps, act_eps, limit=cfg.t_pre)
    errs = np.array([mse(x, y) for x, y in zip(xb, yb, strict=False)])
    mu0, sigma0 = errs.mean(), errs.std()
    assert est.mu0 == pytest.approx(mu0, rel=1e-5) and est.sigma0 == pytest.approx(sigma0, rel=1e-5)

    # stream a fresh episode whose dynamics changed (gain x 4 after step 20) and compare every step
    o = [rng.normal(size=3)] * 3
    est.reset(1)
    seen_high = False
    for t in range(40):
        a = rng.uniform(-1, 1, size=2)
        g = 0.1 if t < 20 else 0.4
        nxt = o[-1] + g * A @ a
        out = est.step(o[-1][None], a[None], nxt[None], active=np.array([t >= 20]))
        if t >= 2:  # history is warm
            m = mse(features(o[-3], o[-2], o[-1], a), nxt - o[-1])
            z = np.clip((m - mu0) / sigma0, 0, 5.0) / 5.0
            assert out["mse"][0] == pytest.approx(m, rel=1e-4)
            assert out["sigma_theta"][0] == pytest.approx(z, abs=1e-6)
            assert out["kappa"][0] == pytest.approx(z + out["sigma_s"][0])
            seen_high |= z > 0.5
        o.append(nxt)
    assert seen_high  # the shift is visible: the check above did compare non-trivial values


def test_bootstrap_ci_is_scipys_bca_and_falls_back_to_percentile():
    x = np.random.default_rng(1).normal(3.0, 2.0, size=25)
    lo, hi = bootstrap_mean_ci(x, n_boot=1500, rng=np.random.default_rng(7))
    ref = stats.bootstrap(
        (x,),
        np.mean,
        n_resamples=1500,
        method="BCa",
        confidence_level=0.95,
        vectorized=True,
        rng=np.random.default_rng(7),
    ).confidence_interval
    assert (lo, hi) == pytest.approx((ref.low, ref.high))
    # and it is a 95 % interval, not a 50 % one: about ±1.96 standard errors
    se = x.std(ddof=1) / np.sqrt(x.size)
    assert (hi - lo) / (2 * se) == pytest.approx(1.96, rel=0.2)


def test_sign_flip_p_matches_scipy_permutation_test_exactly():
    d = np.array([3.1, -0.4, 2.2, 1.7, -1.1, 0.9, 2.8, 0.3, -0.2, 1.4])
    ref = stats.permutation_test(
        (d,), np.mean, permutation_type="samples", alternative="two-sided", n_resamples=np.inf
    ).pvalue
    assert sign_flip_pvalue(d) == pytest.approx(ref)
    assert 0.001 < ref < 0.2


def test_anova_interaction_p_matches_the_2x2_f_test_by_hand():
    rng = np.random.default_rng(3)
    n = 6
    means = {"C1": 10.0, "C2": 9.0, "C3": 8.0, "C4": 5.0}  # interaction: 10 - 9 - 8 + 5 = -2
    ys = {c: m + rng.normal(0, 1.0, n) for c, m in means.items()}
    import pandas as pd

    long = pd.DataFrame([{"condition": c, "return": v} for c in ys for v in ys[c]])
    cell = {c: ys[c].mean() for c in ys}
    grand = np.mean(list(cell.values()))
    row = {0: (cell["C1"] + cell["C3"]) / 2, 1: (cell["C2"] + cell["C4"]) / 2}  # po off / on
    col = {0: (cell["C1"] + cell["C2"]) / 2, 1: (cell["C3"] + cell["C4"]) / 2}  # dyn off / on
    po = {"C1": 0, "C2": 1, "C3": 0, "C4": 1}
    dyn = {"C1": 0, "C2": 0, "C3": 1, "C4": 1}
    ss_int = n * sum((cell[c] - row[po[c]] - col[dyn[c]] + grand) ** 2 for c in cell)
    ss_within = sum(((ys[c] - cell[c]) ** 2).sum() for c in ys)
    f = ss_int / (ss_within / (4 * n - 4))
    assert anova_interaction_p(long) == pytest.approx(stats.f.sf(f, 1, 4 * n - 4), rel=1e-6)
