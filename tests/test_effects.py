"""analysis/effects.py on hand-built episode tables with known answers (no sweep dir, no I/O):
pairing, S_e, fractions, classes, per-configuration rows, headline shares, the representative
case (#13: the tests the module's mutation score is measured with)."""

from __future__ import annotations

import zlib

import numpy as np
import pandas as pd
import pytest

from epistrap.analysis import effects as fx
from epistrap.analysis.stats import anova_interaction_p, bootstrap_mean_ci, sign_flip_pvalue


def _episodes(cid, returns, env="walker2d", obs="mask:1", dyn="action_delay:1", seed=0):
    """``returns``: {episode: {condition: return}} -> long rows as episodes.csv has them."""
    return pd.DataFrame(
        [
            dict(
                configuration_id=cid,
                env=env,
                observation_stressor=obs,
                dynamics_stressor=dyn,
                seed=seed,
                episode=e,
                condition=c,
                **{"return": r},
            )
            for e, per in returns.items()
            for c, r in per.items()
        ]
    )


def _ret(r1, r2, r3, r4):
    return {"C1": r1, "C2": r2, "C3": r3, "C4": r4}


# three paired episodes (S_e by episode 0, 1, 2: 40, 160, 100 -> S = 100) and an incomplete one
# (no C4)
RETURNS = {
    2: _ret(1000, 900, 800, 600),
    0: _ret(1100, 1000, 900, 760),
    1: _ret(900, 800, 700, 440),
    3: {"C1": 5000.0, "C2": 5000.0, "C3": 5000.0},
}


def test_has_delay_and_config_rng():
    assert fx.has_delay("action_delay:1") and fx.has_delay("mass:1.5+action_delay:2")
    assert not fx.has_delay("mass:1.5") and not fx.has_delay("none") and not fx.has_delay(None)
    a = fx.config_rng(3, "cfg-a").random(4)
    # exact: the same seed in the same generator draws the same bits
    assert np.array_equal(a, np.random.default_rng([3, zlib.crc32(b"cfg-a")]).random(4))
    assert not np.array_equal(a, fx.config_rng(3, "cfg-b").random(4))
    assert not np.array_equal(a, fx.config_rng(4, "cfg-a").random(4))


def test_paired_returns_keeps_complete_episodes_in_condition_and_episode_order():
    paired = fx.paired_returns(_episodes("x", RETURNS))
    assert list(paired.columns) == ["C1", "C2", "C3", "C4"]
    assert list(paired.index) == [0, 1, 2]
    assert paired.loc[1].tolist() == [900, 800, 700, 440]
    assert fx.synergy_per_episode(paired).tolist() == [40, 160, 100]  # R2 + R3 - R1 - R4


@pytest.mark.parametrize(
    "s, r1, cls",
    [
        (51.0, 1000.0, "meaningful"),
        (50.0, 1000.0, "marginal"),
        (0.5, 1000.0, "marginal"),
        (0.0, 1000.0, "none"),
        (-10.0, 1000.0, "none"),
        (100.0, 0.0, "none"),
        (100.0, -5.0, "none"),
        (np.nan, 1000.0, "none"),
        (100.0, np.nan, "none"),
        (100.0, np.inf, "none"),
    ],
)
def test_classify_boundaries(s, r1, cls):
    assert fx.classify(s, r1) == cls


def test_a_baseline_of_one_is_positive():
    assert fx.classify(0.06, 1.0) == "meaningful" and fx.classify(0.01, 1.0) == "marginal"
    out = fx.effect_numbers(fx.paired_returns(_episodes("x", {0: _ret(1.0, 0.5, 0.5, -0.2)})))
    assert out["loss_frac_C2"] == pytest.approx(0.5) and out["synergy_frac"] == pytest.approx(0.2)


def test_classify_threshold_is_an_argument():
    assert fx.MEANINGFUL_FRAC == 0.05
    assert fx.classify(60.0, 1000.0, threshold=0.1) == "marginal"
    assert fx.classify(101.0, 1000.0, threshold=0.1) == "meaningful"


def test_effect_numbers_by_hand():
    out = fx.effect_numbers(fx.paired_returns(_episodes("x", RETURNS)))
    r = {"C1": 1000.0, "C2": 900.0, "C3": 800.0, "C4": 600.0}
    for c in r:
        assert out[f"R_{c}"] == pytest.approx(r[c])
    assert out["loss_C2"] == pytest.approx(100) and out["loss_C3"] == pytest.approx(200)
    assert out["loss_C4"] == pytest.approx(400)
    assert out["loss_frac_C3"] == pytest.approx(0.2) and out["loss_frac_C4"] == pytest.approx(0.4)
    assert out["additive_prediction"] == pytest.approx(300) and out[
        "additive_frac"
    ] == pytest.approx(0.3)
    assert out["synergy"] == pytest.approx(100) and out["synergy_frac"] == pytest.approx(0.1)
    assert out["class"] == "meaningful" and out["n_episodes"] == 3


def test_fractions_are_nan_without_a_positive_baseline():
    bad = {0: _ret(0, -10, -20, -50), 1: _ret(0, -10, -20, -50)}
    out = fx.effect_numbers(fx.paired_returns(_episodes("x", bad)))
    assert out["synergy"] == pytest.approx(20)
    assert all(
        np.isnan(out[k]) for k in ("loss_frac_C2", "loss_frac_C4", "additive_frac", "synergy_frac")
    )
    assert out["class"] == "none"


def test_interaction_effects_rows_use_paired_episodes_and_the_configuration_stream():
    eps = pd.concat(
        [
            _episodes("b", RETURNS, dyn="mass:1.5", seed=2),
            _episodes("a", {0: _ret(10, 9, 8, 7), 1: _ret(12, 10, 9, 6)}, obs="mask:2", seed=1),
        ]
    )
    out = fx.interaction_effects(eps, n_boot=300, seed=5)
    assert list(out.columns) == fx.EFFECT_COLUMNS
    assert list(out["configuration_id"]) == ["a", "b"]  # sorted
    b = out.set_index("configuration_id").loc["b"]
    assert (b["env"], b["observation_stressor"], b["dynamics_stressor"], b["seed"]) == (
        "walker2d",
        "mask:1",
        "mass:1.5",
        2,
    )
    assert not b["has_delay"] and b["n_episodes"] == 3 and b["synergy"] == pytest.approx(100)
    s_e = np.array([40.0, 160.0, 100.0])
    assert (b["ci_low"], b["ci_high"]) == bootstrap_mean_ci(s_e, 300, fx.config_rng(5, "b"))
    assert b["p_value"] == pytest.approx(sign_flip_pvalue(s_e)) and b["p_value"] == 0.25  # exact
    complete = _episodes("b", {k: v for k, v in RETURNS.items() if k != 3})
    assert b["p_value_anova"] == pytest.approx(anova_interaction_p(complete))
    assert b["class"] == "meaningful"
    spread = {e: _ret(1000 + 10 * e, 900, 800 + 37 * (e % 3), 600 - 23 * (e % 4)) for e in range(9)}
    wide = _episodes("w", spread)
    s_w = fx.synergy_per_episode(fx.paired_returns(wide)).to_numpy()
    default = fx.interaction_effects(wide).iloc[0]  # n_boot 2000, seed 0
    assert (default["ci_low"], default["ci_high"]) == bootstrap_mean_ci(
        s_w, 2000, fx.config_rng(0, "w")
    )
    assert (default["ci_low"], default["ci_high"]) != bootstrap_mean_ci(
        s_w, 2001, fx.config_rng(0, "w")
    )
    assert (default["ci_low"], default["ci_high"]) != bootstrap_mean_ci(
        s_w, 2000, fx.config_rng(1, "w")
    )
    a = out.set_index("configuration_id").loc["a"]
    assert a["synergy"] == pytest.approx(np.mean([0.0, 1.0])) and a["class"] == "marginal"
    assert a["has_delay"] == True  # noqa: E712 (numpy bool) — its dynamics half is action_delay:1


def test_a_long_configuration_gets_its_monte_carlo_p_from_the_configuration_stream():
    rng = np.random.default_rng(4)
    long_cfg = {
        e: _ret(1000.0, 950.0, 900.0, 850.0 - rng.normal(0, 80)) for e in range(18)
    }  # 18 > 16: Monte Carlo
    eps = _episodes("long", long_cfg)
    row = fx.interaction_effects(eps, n_boot=200, seed=2).iloc[0]
    s_e = fx.synergy_per_episode(fx.paired_returns(eps)).to_numpy()
    stream = fx.config_rng(2, "long")  # the CI draws first, then the sign flips, from one stream
    assert (row["ci_low"], row["ci_high"]) == bootstrap_mean_ci(s_e, 200, stream)
    assert row["p_value"] == sign_flip_pvalue(s_e, rng=stream)
    assert row["p_value"] != sign_flip_pvalue(s_e)  # not the default stream


def test_progress_bar_for_many_configurations_only(capsys):
    many = pd.concat(
        [_episodes(f"c{i:02d}", {0: _ret(10, 9, 8, 7), 1: _ret(11, 9, 8, 7)}) for i in range(21)]
    )
    fx.interaction_effects(many[many.configuration_id != "c20"], n_boot=50)  # 20: no bar
    assert "interaction effects" not in capsys.readouterr().err
    fx.interaction_effects(many, n_boot=50)
    err = capsys.readouterr().err
    assert "interaction effects" in err and "21/21" in err and ("cfg/s" in err or "s/cfg" in err)
    fx.interaction_effects(many.iloc[:16], n_boot=50, progress=True)
    assert "interaction effects" in capsys.readouterr().err
    fx.interaction_effects(many, n_boot=50, progress=False)
    assert "interaction effects" not in capsys.readouterr().err


def _effects_table(rows):
    cols = [
        "configuration_id",
        "env",
        "observation_stressor",
        "dynamics_stressor",
        "seed",
        "has_delay",
        "R_C1",
        "R_C2",
        "R_C3",
        "R_C4",
        "synergy",
        "synergy_frac",
        "class",
    ]
    return pd.DataFrame(rows, columns=cols)


def test_headline_counts_shares_and_worst():
    eff = _effects_table(
        [
            [
                "d1",
                "w",
                "mask:1",
                "action_delay:1",
                0,
                True,
                100,
                90,
                80,
                50,
                20.0,
                0.20,
                "meaningful",
            ],
            [
                "d2",
                "w",
                "mask:2",
                "action_delay:2",
                0,
                True,
                100,
                90,
                80,
                68,
                2.0,
                0.02,
                "marginal",
            ],
            ["m1", "w", "mask:1", "mass:1.5", 0, False, 100, 90, 80, 60, 10.0, 0.10, "meaningful"],
            ["m2", "w", "mask:2", "mass:2.0", 0, False, 100, 90, 80, 80, -10.0, -0.10, "none"],
            ["m3", "w", "mask:3", "gear:0.6", 0, False, -5, -6, -7, -9, 1.0, np.nan, "none"],
            ["z0", "w", "mask:4", "gear:0.6", 0, False, 0, -1, -1, -2, 0.0, np.nan, "none"],
            ["h1", "w", "mask:6", "gear:0.6", 0, False, 0.5, 0.4, 0.3, 0.2, 0.0, 0.0, "none"],
            [
                "big",
                "w",
                "mask:6",
                "mass:2.0",
                0,
                False,
                1000,
                990,
                980,
                940,
                30.0,
                0.03,
                "marginal",
            ],
            ["n9", "w", "mask:4", "mass:2.0", 0, False, 1000, 990, 980, 970, 0.0, 0.0, "none"],
        ]
    )
    h = fx.headline(eff)
    assert (h["n_configurations"], h["n_meaningful"], h["n_marginal"], h["n_none"]) == (9, 2, 2, 5)
    assert (h["n_delay"], h["n_non_delay"], h["n_r1_nonpositive"]) == (2, 7, 2)  # R_1 = -5 and 0
    assert h["frac_meaningful"] == pytest.approx(2 / 9) and h["frac_marginal"] == pytest.approx(
        2 / 9
    )
    assert h["frac_meaningful_delay"] == pytest.approx(0.5)
    assert h["frac_meaningful_non_delay"] == pytest.approx(1 / 7)
    assert h["worst"] == {
        "configuration_id": "d1",
        "synergy": 20.0,
        "synergy_frac": 0.20,
    }  # by share, not units


def test_headline_worst_falls_back_to_synergy_and_shares_are_nan_without_rows():
    eff = _effects_table(
        [
            ["a", "w", "mask:1", "mass:1.5", 0, False, -1, -2, -3, -4, 5.0, np.nan, "none"],
            ["b", "w", "mask:1", "mass:2.0", 0, False, -1, -2, -3, -9, 9.0, np.nan, "none"],
        ]
    )
    h = fx.headline(eff)
    assert h["worst"]["configuration_id"] == "b"
    assert np.isnan(h["frac_meaningful_delay"]) and h["frac_meaningful_non_delay"] == 0.0
    empty = fx.headline(_effects_table([]))
    assert (
        empty["n_configurations"] == 0
        and np.isnan(empty["frac_meaningful"])
        and empty["worst"] is None
    )


def test_representative_averages_seeds_and_pools_their_episodes():
    s0 = {0: _ret(1000, 900, 800, 500), 1: _ret(1000, 950, 850, 600)}  # S_e 200, 200
    s1 = {0: _ret(800, 700, 600, 300), 1: _ret(900, 800, 800, 500)}  # S_e 200, 200
    other = {0: _ret(10, 10, 10, 10), 1: _ret(10, 10, 10, 10)}
    eps = pd.concat(
        [
            _episodes("r0", s0, env="Walker2d", seed=0),
            _episodes("r1", s1, env="Walker2d", seed=1),
            *[_episodes(f"h{i}", other, env="hopper", seed=i) for i in range(3)],
            _episodes("x", other, env="Walker2d", obs="mask:2", seed=0),  # one half only: not it
            _episodes("y", other, env="Walker2d", dyn="mass:1.5", seed=0),
        ]
    )
    eff = fx.interaction_effects(eps, n_boot=50)
    rep = fx.representative(eff, eps)
    assert (
        rep["env"] == "Walker2d"
        and rep["configuration_ids"] == ["r0", "r1"]
        and rep["seeds"] == [0, 1]
    )
    r = {"C1": 925.0, "C2": 837.5, "C3": 762.5, "C4": 475.0}
    for c in r:
        assert rep[f"R_{c}"] == pytest.approx(r[c])
    assert rep["loss_frac_C4"] == pytest.approx(450 / 925)
    assert rep["loss_frac_C2"] == pytest.approx(87.5 / 925) and rep[
        "loss_frac_C3"
    ] == pytest.approx(162.5 / 925)
    assert rep["additive_frac"] == pytest.approx((87.5 + 162.5) / 925)
    assert rep["synergy"] == pytest.approx(200) and rep["synergy_frac"] == pytest.approx(200 / 925)
    assert rep["n_episodes"] == 4
    assert rep["p_value"] == pytest.approx(sign_flip_pvalue([200.0] * 4))
    long = pd.concat([_episodes("r0", s0), _episodes("r1", s1)])
    assert rep["p_value_anova"] == pytest.approx(
        anova_interaction_p(long, block="configuration_id")
    )


def test_representative_p_pools_seeds_and_uses_its_own_stream_beyond_exact_enumeration():
    rng = np.random.default_rng(9)
    per_seed = []
    for _seed in range(2):  # 2 x 9 = 18 pooled episodes: Monte Carlo sign flips
        r1 = rng.normal(1000, 30, 9)
        per_seed.append(
            {
                e: _ret(r1[e], r1[e] - 50, r1[e] - 80, r1[e] - 130 - rng.normal(0, 60))
                for e in range(9)
            }
        )
    eps = pd.concat([_episodes(f"r{s}", per_seed[s], seed=s) for s in range(2)])
    eff = fx.interaction_effects(eps, n_boot=50)
    s_all = np.concatenate(
        [fx.synergy_per_episode(fx.paired_returns(_episodes("x", p))).to_numpy() for p in per_seed]
    )
    rep = fx.representative(eff, eps)
    assert rep["n_episodes"] == 18
    assert rep["p_value"] == sign_flip_pvalue(s_all, rng=fx.config_rng(0, "representative"))
    assert 0.01 < rep["p_value"] < 0.9
    assert fx.representative(eff, eps, seed=1)["p_value"] == sign_flip_pvalue(
        s_all, rng=fx.config_rng(1, "representative")
    )
    assert fx.representative(eff, eps, seed=1)["p_value"] != rep["p_value"]


def test_representative_without_walker_takes_the_env_with_most_seeds_and_none_when_absent():
    one = {0: _ret(10, 9, 8, 5), 1: _ret(10, 9, 8, 6)}
    eps = pd.concat(
        [
            _episodes("h0", one, env="hopper", seed=0),
            _episodes("a0", one, env="ant", seed=0),
            _episodes("a1", one, env="ant", seed=1),
        ]
    )
    eff = fx.interaction_effects(eps, n_boot=50)
    assert fx.representative(eff, eps)["env"] == "ant"
    assert fx.representative(eff[eff["observation_stressor"] == "none"], eps) is None
