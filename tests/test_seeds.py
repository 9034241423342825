"""Agent families by training seed (epistrap.paths) and the across-seed statistics of
epistrap.analysis.seeds (Agarwal et al. 2021; rliable's IQM and probability of improvement)."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # epistrap, if not pip-installed
from epistrap import paths  # noqa: E402
from epistrap.analysis.seeds import (  # noqa: E402
    _trimmed_rows,
    bootstrap_family,
    family_stats,
    iqm,
    per_configuration_table,
    poi_ci,
    probability_of_improvement,
    probability_of_improvement_table,
    seed_aggregates,
    seed_values,
)
from epistrap.utils import EpistrapError  # noqa: E402


# ------------------------------------------------------------------ IQM
def test_iqm_by_hand():
    # 8 values sorted 1 2 3 4 5 6 7 100: floor(8/4) = 2 dropped each end -> (3+4+5+6)/4 = 4.5
    assert iqm([7, 100, 1, 3, 5, 2, 4, 6]) == 4.5
    # 10 values 1..10: floor(10/4) = 2 dropped each end -> mean(3..8) = 5.5
    assert iqm([10, 1, 9, 2, 8, 3, 7, 4, 6, 5]) == 5.5
    # 7 values: floor(7/4) = 1 dropped each end -> (2+3+4+5+50)/5 = 12.8; NaN is absent
    assert iqm([1, 2, 3, 4, 5, 50, 1000, np.nan]) == pytest.approx(12.8)
    assert iqm([3, 5]) == 4.0  # floor(2/4) = 0: nothing dropped
    assert np.isnan(iqm([np.nan])) and np.isnan(iqm([]))


def test_iqm_is_scipy_trim_mean_quarter_and_rows_may_be_ragged():
    from scipy.stats import trim_mean

    rng = np.random.default_rng(3)
    rows = [rng.standard_cauchy(n) for n in (1, 4, 5, 11, 40)]
    for x in rows:
        assert iqm(x) == pytest.approx(trim_mean(x, 0.25))
    padded = np.full((len(rows), 40), np.nan)
    for i, x in enumerate(rows):
        padded[i, : len(x)] = x
    np.testing.assert_allclose(_trimmed_rows(padded), [trim_mean(x, 0.25) for x in rows])


# ------------------------------------------------------------------ probability of improvement
def test_probability_of_improvement_by_enumeration():
    # one configuration: x = 1, 3, 3 vs y = 3, 0; pairs 1v3 0, 1v0 1, 3v3 ½, 3v0 1, 3v3 ½, 3v0 1
    assert probability_of_improvement([[1], [3], [3]], [[3], [0]]) == pytest.approx(4 / 6)
    # second configuration x = 5, 5, 5 vs y = 6, 4: each x wins 1 of 2 -> ½; mean (2/3 + 1/2) / 2
    x, y = [[1, 5], [3, 5], [3, 5]], [[3, 6], [0, 4]]
    assert probability_of_improvement(x, y) == pytest.approx(7 / 12)
    assert probability_of_improvement(y, x) == pytest.approx(5 / 12)  # ties split: sums to 1
    assert probability_of_improvement([[2]], [[2]]) == 0.5  # a tie counts ½
    assert probability_of_improvement([[1, 2], [1, 2]], [[1, 2], [1, 2]]) == 0.5
    # a configuration without a score on one side is left out: only the first counts (x > y)
    assert probability_of_improvement([[1, np.nan]], [[0, 5]]) == 1.0


def test_probability_of_improvement_is_mann_whitney_u_over_pairs():
    from scipy.stats import mannwhitneyu

    rng = np.random.default_rng(5)
    x, y = rng.integers(0, 4, (4, 6)).astype(float), rng.integers(0, 4, (3, 6)).astype(float)
    u = [mannwhitneyu(x[:, m], y[:, m]).statistic / 12 for m in range(6)]
    assert probability_of_improvement(x, y) == pytest.approx(np.mean(u))


def test_probability_of_improvement_ci_needs_two_seeds_each_and_brackets_the_estimate():
    rng = np.random.default_rng(0)
    x, y = rng.normal(1, 1, (4, 30)), rng.normal(0, 1, (3, 30))
    lo, hi = poi_ci(x, y, 500, np.random.default_rng(0))
    assert 0 <= lo <= probability_of_improvement(x, y) <= hi <= 1
    assert np.isnan(poi_ci(x[:1], y, 500, np.random.default_rng(0))).all()


# ------------------------------------------------------------------ stratified bootstrap
def test_bootstrap_draws_configurations_within_each_drawn_seed_only():
    # seed A scores 0 on its 2 configurations, seed B 10 on its 5: a resampled seed mean is 0
    # or 10 whatever configurations are drawn, so the family mean is 0, 5 or 10 and never mixes
    means, iqms = bootstrap_family([np.zeros(2), np.full(5, 10.0)], 400, np.random.default_rng(1))
    assert set(np.round(means, 12)) == {0.0, 5.0, 10.0}
    # pooled IQM: AA 0; BB 10; A and B: 0 0 10 10 10 10 10, one dropped each end -> 40 / 5 = 8
    assert set(np.round(iqms, 12)) == {0.0, 8.0, 10.0}
    # seeds only: A = [0, 2] and B = [10, 12] stay whole -> means 1, 6 or 11
    means, _ = bootstrap_family(
        [np.array([0.0, 2.0]), np.array([10.0, 12.0])],
        400,
        np.random.default_rng(1),
        resample_configurations=False,
    )
    assert set(np.round(means, 12)) == {1.0, 6.0, 11.0}


def test_family_stats_ci_brackets_the_estimate_shrinks_with_seeds_and_is_reproducible():
    cfg = np.linspace(-1, 1, 10)
    few = [cfg + s for s in (0.0, 1.0, 2.0)]
    many = few * 4  # the same seed-to-seed spread, 12 seeds
    a = family_stats(few, 2000, np.random.default_rng(0))
    b = family_stats(many, 2000, np.random.default_rng(0))
    assert a["n_seeds"] == 3 and a["n_configurations"] == 30
    assert a["mean"] == pytest.approx(1.0) and a["sd"] == pytest.approx(1.0)
    assert a["iqm"] == pytest.approx(iqm(np.concatenate(few)))
    for r in (a, b):
        assert r["mean_ci_low"] < r["mean"] < r["mean_ci_high"]
        assert r["iqm_ci_low"] < r["iqm"] < r["iqm_ci_high"]
    assert b["mean_ci_high"] - b["mean_ci_low"] < 0.7 * (a["mean_ci_high"] - a["mean_ci_low"])
    assert family_stats(few, 2000, np.random.default_rng(0)) == a
    assert family_stats(few, 2000, np.random.default_rng(1)) != a
    one = family_stats([cfg], 2000, np.random.default_rng(0))
    assert one["n_seeds"] == 1 and np.isnan([one["sd"], one["mean_ci_low"]]).all()


# ------------------------------------------------------------------ tables on synthetic effects
def _effects() -> pd.DataFrame:
    """robust_single seeds 0 (plain name) and 1, nominal seed 1 only; 4 configurations each,
    R_C1 = 1000 + 100 * configuration index + 500 * (robust_single seed 1)."""
    rows = []
    for agent, shift, frac in (("robust_single", 0, 0.1), ("robust_single@1", 500, 0.3)) + (
        ("nominal", 2000, 0.5),
    ):
        for i in range(4):
            rows.append(
                dict(
                    agent=agent,
                    configuration_id=f"walker2d|mask:1|action_delay:1|seed{i}",
                    R_C1=1000 + 100 * i + shift,
                    loss_frac_C2=frac,
                    loss_frac_C3=frac,
                    loss_frac_C4=frac + 0.1,
                    synergy_frac=0.05 if agent == "nominal" else 5.0,
                    **{"class": "meaningful" if i < 2 or agent == "nominal" else "none"},
                )
            )
    return pd.DataFrame(rows)


def test_seed_aggregates_two_seed_family_aggregated_single_seed_family_without_ci():
    per = per_configuration_table(_effects())
    agg = seed_aggregates(per, ["R_C1", "S_frac", "meaningful"], n_boot=500, seed=0)
    assert list(agg["family"]) == ["nominal"] * 3 + ["robust_single"] * 3  # AGENTS order
    rs = agg[agg["family"] == "robust_single"].set_index("metric")
    assert rs.loc["R_C1", "n_seeds"] == 2 and rs.loc["R_C1", "seeds"] == "0;1"
    assert rs.loc["R_C1", "agents"] == "robust_single;robust_single@1"
    # per seed: mean(1000, 1100, 1200, 1300) = 1150 and 1650; mean 1400; SD |1650-1150|/√2
    assert rs.loc["R_C1", "per_seed"] == "1150;1650"
    assert rs.loc["R_C1", "mean"] == 1400 and rs.loc["R_C1", "sd"] == pytest.approx(500 / 2**0.5)
    assert rs.loc["R_C1", "mean_ci_low"] < 1400 < rs.loc["R_C1", "mean_ci_high"]
    # every seed scores S = 5.0 on every configuration: the CI is exactly [5, 5] although the
    # other family in the same table scores 0.05 (strata never mix)
    s = rs.loc["S_frac"]
    assert (s["mean"], s["mean_ci_low"], s["mean_ci_high"]) == (5.0, 5.0, 5.0)
    assert (s["iqm"], s["iqm_ci_low"], s["iqm_ci_high"]) == (5.0, 5.0, 5.0)
    assert rs.loc["meaningful", "mean"] == 0.5 and np.isnan(rs.loc["meaningful", "iqm"])
    nom = agg[agg["family"] == "nominal"].set_index("metric")
    assert nom.loc["R_C1", "n_seeds"] == 1 and nom.loc["R_C1", "seeds"] == "1"
    assert nom.loc["R_C1", "mean"] == 3150 and nom.loc["S_frac", "mean"] == 0.05
    assert nom[["sd", "mean_ci_low", "mean_ci_high", "iqm_ci_low"]].isna().all().all()


def test_seed_values_long_table_one_row_per_seed_and_metric():
    vals = seed_values(per_configuration_table(_effects()), ["R_C1", "L2_frac"])
    assert len(vals) == 6
    rs = vals[(vals["family"] == "robust_single") & (vals["metric"] == "L2_frac")]
    assert list(rs["agent"]) == ["robust_single", "robust_single@1"]
    assert list(rs["train_seed"]) == [0, 1] and list(rs["value"]) == pytest.approx([0.1, 0.3])
    assert set(vals["n_configurations"]) == {4}


def test_probability_of_improvement_table_pairs_and_direction():
    per = per_configuration_table(_effects())
    poi = probability_of_improvement_table(per, ["R_C1", "L2_frac"], n_boot=200, seed=0)
    assert len(poi) == 2 and set(poi["family_x"]) == {"nominal"}
    r = poi.set_index("metric")
    # R_C1: nominal (3000 + 100 i) beats both robust seeds on every configuration
    assert r.loc["R_C1", "p_x_greater"] == 1.0 and r.loc["R_C1", "p_improvement"] == 1.0
    # L2: nominal 0.5 > 0.1 and 0.3 -> P(X > Y) = 1, and lower is better -> P(X better) = 0
    assert r.loc["L2_frac", "p_x_greater"] == 1.0 and r.loc["L2_frac", "p_improvement"] == 0.0
    assert (r["n_seeds_x"] == 1).all() and (r["n_seeds_y"] == 2).all()
    assert (r["n_configurations"] == 4).all() and r[["ci_low", "ci_high"]].isna().all().all()


def test_per_configuration_table_takes_the_c4_kappa_validity_rows():
    eff = _effects()
    val = eff[["agent", "configuration_id"]].assign(condition="C4", auroc=0.9, detection_rate=1.0)
    val = pd.concat([val, val.assign(condition="C2", auroc=0.1)])
    per = per_configuration_table(eff, val)
    assert len(per) == 12 and (per["kappa_auroc_C4"] == 0.9).all()
    assert list(per.loc[per["agent"] == "robust_single@1", "train_seed"]) == [1] * 4


def test_per_configuration_table_takes_the_mean_c4_information_score_of_the_episodes():
    eff = _effects()
    cid = eff["configuration_id"].iloc[0]
    ep = pd.DataFrame(
        dict(agent="robust_single", configuration_id=cid, condition=["C1", "C1", "C4", "C4"],
             seed=[0, 1, 0, 1], fell=False, **{"return": [100.0, 100.0, 50.0, 30.0]},
             cost_sum=[0.0, 0.0, 0.0, 100.0], frac_high=[0.0, 0.0, 0.4, 0.0])
    )  # fmt: skip
    per = per_configuration_table(eff.assign(R_C4=eff["R_C1"] / 2), episodes=ep)
    assert (per["R_C4"] == per["R_C1"] / 2).all()  # the compound condition's return rides along
    # C4 scores: 50/100 − 0.25·0 − 0.25·0.4 = 0.4 and 30/100 − 0.25·(100/100) − 0 = 0.05
    row = per[(per["agent"] == "robust_single") & (per["configuration_id"] == cid)]
    assert row["info_score_C4"].item() == pytest.approx(0.225)
    assert per["info_score_C4"].isna().sum() == len(per) - 1  # no episodes: no score
    assert "info_score_C4" not in per_configuration_table(eff, episodes=ep.drop(columns="cost_sum"))


def seed_section(effects, out, n_boot, seed):
    """What run_analyze does with the seed tables: render them and write the three CSVs."""
    from epistrap.analysis.report import seed_markdown
    from epistrap.analysis.seeds import METRICS, SEED_FILES, seed_tables

    tables = seed_tables(effects, n_boot, seed)
    if not tables:
        return []
    out.mkdir(parents=True, exist_ok=True)
    for key, df in tables.items():
        df.to_csv(out / SEED_FILES[key], index=False)
    return seed_markdown(tables["seed_aggregates"], tables["probability_of_improvement"],
                         n_boot, seed, metrics=METRICS)  # fmt: skip


def test_seed_section_writes_three_csvs_or_nothing(tmp_path):
    out = tmp_path / "analysis"
    lines = seed_section(_effects(), out, n_boot=200, seed=0)
    text = "\n".join(lines)
    assert lines[0].startswith("## Across training seeds") and "### Probability of" in text
    assert "| nominal | R_C1 | 1 | 1: 3150 | 3150 | n/a | 3150 |" in text  # one seed: no CI
    assert "| robust_single | R_C1 | 2 | 0: 1150, 1: 1650 | 1400 [" in text
    names = {"seed_aggregates.csv", "seed_values.csv", "probability_of_improvement.csv"}
    assert {p.name for p in out.iterdir()} == names
    agg = pd.read_csv(out / "seed_aggregates.csv")
    assert agg.loc[(agg.family == "robust_single") & (agg.metric == "R_C1"), "n_seeds"].item() == 2
    single = _effects()
    single = single[single["agent"] != "robust_single@1"]
    assert seed_section(single, tmp_path / "none", n_boot=200, seed=0) == []
    assert not (tmp_path / "none").exists()


# ------------------------------------------------------------------ families by name and seed
def test_default_seed_by_name_is_the_shipped_agent():
    for name, seed in (("robust_single", 0), ("nominal", 1)):
        path, aid = paths.resolve_checkpoint(f"{name}@{seed}")
        assert aid == name and path == paths.reference_checkpoint(name) and path.is_file()
        assert paths.resolve_checkpoint(name) == (path, name)
        assert seed in paths.family_seeds(name)


def test_unknown_seed_is_a_one_line_error_listing_the_shipped_seeds():
    with pytest.raises(EpistrapError) as e:
        paths.resolve_checkpoint("robust_single@7")
    msg = str(e.value)
    assert "\n" not in msg
    assert msg.startswith(
        "checkpoint=robust_single@7: no such seed (shipped seeds of robust_single: "
    )
    assert msg.endswith(f"{', '.join(map(str, paths.family_seeds('robust_single')))})")
    assert "0" in msg.split(": ")[-1]
    with pytest.raises(EpistrapError, match="integer seed"):
        paths.resolve_checkpoint("robust_single@x")


def test_family_of_several_ids():
    assert paths.family_of("nominal") == ("nominal", 1)
    assert paths.family_of("robust_single") == ("robust_single", 0)
    assert paths.family_of("robust_single@1") == ("robust_single", 1)
    assert paths.family_of("ckpt-1a2b3c4d") == ("ckpt-1a2b3c4d", None)
    assert paths.family_of("myrecipe@12") == ("myrecipe", 12)
    assert paths.family_of("robust_single@x") == ("robust_single@x", None)
    assert paths.family_of("robust_single@01") == ("robust_single@01", None)
    assert paths.agent_id("nominal", 1) == "nominal" and paths.agent_id("nominal", 2) == "nominal@2"


@pytest.fixture
def seeded_assets(tmp_path, monkeypatch):
    """robust_single: plain folder seed 0, _s1 shipped, _s3 without checkpoint, _s01 and _s0
    ignored; nominal: plain folder seed 1 and _s2; adaptive: only an (ignored) _s0."""
    for folder, seed in (("walker2d_robust_single", 0), ("walker2d_lstm_ppo", 1)):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "summary.json").write_text(json.dumps({"seed": seed}))
    for folder in (
        ("walker2d_robust_single", "walker2d_lstm_ppo")
        + tuple(f"walker2d_robust_single_s{s}" for s in ("1", "01", "0"))
        + ("walker2d_lstm_ppo_s2",)
    ):
        (tmp_path / folder).mkdir(exist_ok=True)
        (tmp_path / folder / "checkpoint.pt").write_bytes(folder.encode())
    (tmp_path / "walker2d_robust_single_s3").mkdir()
    (tmp_path / "walker2d_adaptive").mkdir()  # default seed 0 not shipped: its _s0 is ignored
    (tmp_path / "walker2d_adaptive" / "summary.json").write_text(json.dumps({"seed": 0}))
    (tmp_path / "walker2d_adaptive_s0").mkdir()
    (tmp_path / "walker2d_adaptive_s0" / "checkpoint.pt").write_bytes(b"x")
    monkeypatch.setattr(paths, "assets_dir", lambda: tmp_path)
    return tmp_path


def test_extra_seeds_resolve_from_their_asset_folders(seeded_assets):
    assert paths.family_seeds("robust_single") == [0, 1]
    assert paths.family_seeds("nominal") == [1, 2] and paths.family_seeds("adaptive") == []
    s1 = seeded_assets / "walker2d_robust_single_s1"
    assert paths.resolve_checkpoint("robust_single@1") == (s1 / "checkpoint.pt", "robust_single@1")
    assert paths.agent_dir("robust_single@1") == s1
    assert paths.resolve_checkpoint("nominal@1")[1] == "nominal"
    assert paths.resolve_checkpoint("nominal@2")[1] == "nominal@2"
    assert paths.resolve_checkpoint(str(s1)) == (s1 / "checkpoint.pt", "robust_single@1")
    assert paths.shipped_agent_ids() == ["nominal", "nominal@2", "robust_single", "robust_single@1"]
    with pytest.raises(EpistrapError) as e:
        paths.resolve_checkpoint("robust_single@3")
    assert str(e.value) == (
        "checkpoint=robust_single@3: no such seed (shipped seeds of robust_single: 0, 1)"
    )
    with pytest.raises(EpistrapError, match="not shipped in this install"):
        paths.resolve_checkpoint("adaptive@0")


def test_is_agent_ref_tells_names_from_paths(tmp_path, monkeypatch):
    assert paths.is_agent_ref("nominal") and paths.is_agent_ref("nominal@2")
    assert not paths.is_agent_ref("nominal@2.pt") and not paths.is_agent_ref("runs/nominal@2")
    assert not paths.is_agent_ref("foo@1") and not paths.is_agent_ref("/x/checkpoint.pt")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "nominal@3").mkdir()  # an existing run dir of that name stays a path
    assert not paths.is_agent_ref("nominal@3")


def test_run_analyze_writes_the_seed_section_for_a_family_with_two_seeds(tmp_path):
    """A sweep with robust_single@0 (its plain name), robust_single@1 and nominal: the seed
    CSVs and the summary.md section appear, the families' rows are right; with one seed per
    family neither does."""
    from analysis_fixtures import paired, write_job

    from epistrap.analysis import run_analyze

    sd = tmp_path / "sweep"
    sd.mkdir()
    for agent, r1 in [("robust_single", 1000), ("robust_single@1", 1200), ("nominal", 3000)]:
        for s in (0, 1):
            write_job(sd, f"{agent}_{s}", cid=f"A{s}", seed=s, agent=agent,
                      returns=paired(r1, 0.9 * r1, 0.8 * r1, 0.5 * r1))  # fmt: skip
    out = run_analyze(sd, n_boot=50)
    agg = pd.read_csv(out / "seed_aggregates.csv")
    rs = agg[(agg.family == "robust_single") & (agg.metric == "R_C1")].iloc[0]
    assert rs.n_seeds == 2 and rs["mean"] == pytest.approx(1100.0)
    r4 = agg[(agg.family == "robust_single") & (agg.metric == "R_C4")].iloc[0]
    assert r4["mean"] == pytest.approx(550.0)  # C4 = half of R_C1 for both seeds
    assert agg[(agg.family == "nominal") & (agg.metric == "R_C1")].n_seeds.item() == 1
    assert (out / "probability_of_improvement.csv").is_file()
    text = (out / "summary.md").read_text()
    heads = [ln for ln in text.splitlines() if ln.startswith("## ")]
    assert heads.index("## Across training seeds (issue #23; Agarwal et al. 2021)") < next(
        i for i, h in enumerate(heads) if h.startswith("## epistrap analysis of")
    )  # the section sits with the side-by-side tables, before the per-agent sections
    # one seed per family: no seed files, no section
    for job in sd.glob("robust_single@1_*"):
        shutil.rmtree(job)
    shutil.rmtree(out)
    out = run_analyze(sd, n_boot=50)
    assert not (out / "seed_aggregates.csv").exists()
    assert "Across training seeds" not in (out / "summary.md").read_text()
