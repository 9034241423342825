"""`epistrap analyze` backend on synthetic sweeps with known returns (paper Sec. 1.2, Fig. 2)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from analysis_fixtures import EXPECTED, build_sweep, paired, write_job

from epistrap.analysis import load_analysis, run_analyze
from epistrap.analysis.effects import classify, headline
from epistrap.analysis.stats import (
    anova_interaction_p,
    bootstrap_mean_ci,
    sign_flip_pvalue,
)
from epistrap.utils import EpistrapError

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def analysed(tmp_path_factory):
    sweep = build_sweep(tmp_path_factory.mktemp("sweep") / "multirun")
    out = run_analyze(sweep, n_boot=400, seed=0)
    return sweep, out, load_analysis(out)


def _row(tables, cid):
    eff = tables["interaction_effects"]
    return eff[eff["configuration_id"] == cid].iloc[0]


def test_default_out_dir_and_contract_columns(analysed):
    sweep, out, t = analysed
    assert out == sweep / "analysis"
    required = [
        "configuration_id",
        "R_C1",
        "R_C2",
        "R_C3",
        "R_C4",
        "loss_C2",
        "loss_C3",
        "loss_C4",
        "additive_prediction",
        "synergy",
        "synergy_frac",
        "ci_low",
        "ci_high",
        "p_value",
        "class",
        "env",
        "observation_stressor",
        "dynamics_stressor",
        "seed",
        "has_delay",
        "n_episodes",
        "loss_frac_C2",
        "loss_frac_C3",
        "loss_frac_C4",
        "additive_frac",
        "p_value_anova",
    ]
    assert set(required) <= set(t["interaction_effects"].columns)
    assert sorted(t["interaction_effects"]["configuration_id"]) == ["A0", "A1", "B0", "C0"]


@pytest.mark.parametrize("cid", sorted(EXPECTED))
def test_known_synergy_losses_and_class(analysed, cid):
    r = _row(analysed[2], cid)
    r1, r2, r3, r4 = EXPECTED[cid]["R"]
    approx = lambda x: pytest.approx(x, abs=1e-9)  # noqa: E731
    assert [r.R_C1, r.R_C2, r.R_C3, r.R_C4] == [approx(v) for v in (r1, r2, r3, r4)]
    assert (r.loss_C2, r.loss_C3, r.loss_C4) == (approx(r1 - r2), approx(r1 - r3), approx(r1 - r4))
    assert r.additive_prediction == approx(2 * r1 - r2 - r3)
    assert r.synergy == approx(EXPECTED[cid]["synergy"])
    assert r.synergy_frac == approx(EXPECTED[cid]["synergy"] / r1)
    assert r.loss_frac_C2 == approx((r1 - r2) / r1) and r.loss_frac_C4 == approx((r1 - r4) / r1)
    assert r.additive_frac == approx((2 * r1 - r2 - r3) / r1)
    assert r["class"] == EXPECTED[cid]["cls"]
    assert r.n_episodes == 5


def test_delay_flag_reads_plus_joined_halves(analysed):
    eff = analysed[2]["interaction_effects"].set_index("configuration_id")
    assert eff["has_delay"].to_dict() == {"A0": True, "A1": True, "B0": False, "C0": True}


def test_headline_shares_and_summary(analysed):
    _, out, t = analysed
    h = headline(t["interaction_effects"])
    assert h["frac_meaningful"] == 0.5 and h["frac_marginal"] == 0.25
    assert h["frac_meaningful_delay"] == pytest.approx(2 / 3)
    assert h["frac_meaningful_non_delay"] == 0.0
    assert h["worst"]["configuration_id"] == "A0"
    md = (out / "summary.md").read_text()
    for text in (
        "50 % (2)",
        "25 % (1)",
        "67 % (of 3)",
        "0 % (of 1)",
        "31 % (310.00 units, A0)",
        # representative = mean over seeds 0/1 of mask:1 x action_delay:1
        "PO alone −20 %, dynamics alone −26 %, additive −46 %, observed −76 %",
        "PO alone −19 %, dynamics alone −27 %, additive −46 %, observed −77 %",
        "13 %",
        "12 %",
        "23 %",
        "9 %",
        "52 %",
        "413.19",
        "< 1e-4",
        "0.036",
        "0.089",
        "0.332",
        "0.496",
    ):
        assert text in md, text


def test_classify_thresholds_and_nonpositive_baseline():
    assert classify(50.01, 1000) == "meaningful"
    assert classify(50.0, 1000) == "marginal"  # S <= 5 % is marginal
    assert classify(1e-9, 1000) == "marginal"
    assert classify(0.0, 1000) == "none" and classify(-5, 1000) == "none"
    assert classify(100, 0) == "none" and classify(100, -10) == "none"
    assert classify(float("nan"), 1000) == "none"


def test_bootstrap_ci_brackets_true_s_and_is_nan_safe(analysed):
    a0 = _row(analysed[2], "A0")
    assert a0.ci_low < 310.0 < a0.ci_high
    c0 = _row(analysed[2], "C0")  # every S_e == 0: a point interval
    assert c0.ci_low == 0.0 == c0.ci_high
    for x in ([], [1.0], [np.nan, 2.0]):
        lo, hi = bootstrap_mean_ci(x, 100)
        assert math.isnan(lo) and math.isnan(hi)
    lo, hi = bootstrap_mean_ci([1.0, 2.0, 3.0, 4.0, 10.0], 500, np.random.default_rng(1))
    assert lo < 4.0 < hi


def test_sign_flip_exact_by_hand():
    # S_e = (3, 1, -1), observed sum 3. The 8 sign patterns give sums
    # 3+1-1=3, 3+1+1=5, 3-1-1=1, 3-1+1=3, -3+1-1=-3, -3+1+1=-1, -3-1-1=-5, -3-1+1=-3;
    # |sum| >= 3 for 6 of 8 -> p = 0.75.
    assert sign_flip_pvalue([3, 1, -1]) == 0.75
    # (1, 2, 3): only +-(1+2+3) reach |6| -> 2/8
    assert sign_flip_pvalue([1, 2, 3]) == 0.25
    assert sign_flip_pvalue([0.0, 0.0]) == 1.0
    assert sign_flip_pvalue([5.0]) == 1.0
    assert math.isnan(sign_flip_pvalue([]))


def test_sign_flip_monte_carlo_matches_exact():
    d = np.random.default_rng(3).normal(0.4, 1.0, 12)
    exact = sign_flip_pvalue(d)
    mc = sign_flip_pvalue(d, exact_max_n=0, rng=np.random.default_rng(0))
    assert abs(mc - exact) < 0.02
    # all-positive n = 20: exact p = 2 / 2^20, Monte Carlo floor is 1 / (1 + 10 000)
    assert sign_flip_pvalue(np.ones(20), rng=np.random.default_rng(0)) <= 3 / 10_001


def _long(cells, deviations):
    rows = []
    for cond, mean in cells.items():
        for e, dev in enumerate(deviations[cond]):
            rows.append({"condition": cond, "episode": e, "return": mean + dev})
    return pd.DataFrame(rows)


def test_anova_interaction_strong_vs_additive():
    dev = [5.0, -5.0, 3.0, -3.0, 1.0, -1.0, 0.0, 2.0, -2.0, 0.0]
    shuffled = {c: list(np.roll(dev, i)) for i, c in enumerate(("C1", "C2", "C3", "C4"))}
    strong = _long({"C1": 1000, "C2": 950, "C3": 950, "C4": 500}, shuffled)
    assert anova_interaction_p(strong) < 1e-4
    additive = _long({"C1": 1000, "C2": 900, "C3": 800, "C4": 700}, shuffled)
    assert anova_interaction_p(additive) > 0.9
    single = _long({c: 1.0 for c in ("C1", "C2", "C3", "C4")}, {c: [0.0] for c in shuffled})
    assert math.isnan(anova_interaction_p(single))


def test_failed_and_malformed_jobs_listed_rest_analysed(analysed):
    _, out, t = analysed
    failed = t["failed_jobs"].set_index("job")
    assert set(failed.index) == {"4", "5", "10"}
    assert failed.loc["4", "status"] == "failed"
    assert "RuntimeError: MuJoCo diverged" in failed.loc["4", "reason"]
    assert failed.loc["5", "reason"] == "episodes.csv missing columns: return"
    assert failed.loc["10", "status"] == "missing" and failed.loc["10", "configuration_id"] == "X0"
    assert "configuration_id=X0" in failed.loc["10", "overrides"]
    md = (out / "summary.md").read_text()
    assert "## Failed / missing jobs" in md
    for text in ("MuJoCo diverged", "episodes.csv missing columns: return", "| 10 | X0 |"):
        assert text in md
    assert "3: no trace.csv" in md  # a job without a trace is analysed and noted


def test_kappa_tables_known_values(analysed):
    t = analysed[2]
    kc = t["kappa_by_condition"].set_index("condition")
    assert kc["kappa_mean"].to_dict() == pytest.approx(
        {"C1": 0.04, "C2": 0.09, "C3": 0.33, "C4": 0.5}
    )
    assert kc["paper_kappa_mean"].to_dict() == {"C1": 0.036, "C2": 0.089, "C3": 0.332, "C4": 0.496}
    assert (kc["kappa_ci_low"] <= kc["kappa_mean"]).all()
    assert (kc["kappa_mean"] <= kc["kappa_ci_high"]).all()
    # 3 traced configurations x 50 post-onset steps; pre-onset (all low) excluded
    assert (kc["n_trace_steps"] == 150).all()
    assert kc.loc["C1", "occupancy_low"] == 1.0
    assert (kc.loc["C2", "occupancy_low"], kc.loc["C2", "occupancy_transition"]) == (0.5, 0.5)
    assert kc.loc["C3", "occupancy_transition"] == 1.0
    assert kc.loc["C4", "occupancy_transition"] == pytest.approx(0.2)
    assert kc.loc["C4", "occupancy_high"] == pytest.approx(0.8)
    kcfg = t["kappa_by_configuration"]
    assert len(kcfg) == 16
    assert kcfg[kcfg["configuration_id"] == "C0"]["occupancy_low"].isna().all()


def test_outputs_exist_pngs_and_no_tmp(analysed):
    sweep, out, t = analysed
    for name in (
        "interaction_effects.csv",
        "kappa_by_condition.csv",
        "kappa_by_configuration.csv",
        "failed_jobs.csv",
        "summary.md",
        "tables.tex",
    ):
        assert (out / name).stat().st_size > 0, name
    for name in (
        "figure2_replica.png",
        "synergy_heatmap.png",
        "kappa_by_condition.png",
        "loss_bars.png",
    ):
        data = (out / name).read_bytes()
        assert data[:8] == PNG and len(data) > 2000, name
    tex = (out / "tables.tex").read_text()
    assert tex.count(r"\begin{tabular}") == 2 and r"\toprule" in tex and r"\bottomrule" in tex
    assert "R_C1" not in tex and r"R\_C1" in tex  # escaped
    assert not list(sweep.rglob("*.tmp"))
    assert t["interaction_effects"]["has_delay"].dtype == bool


def test_rerun_is_deterministic_and_skips_analysis_dir(analysed, tmp_path):
    sweep, out, _ = analysed
    other = run_analyze(sweep, out_dir=tmp_path / "again", n_boot=400, seed=0)
    a = (out / "interaction_effects.csv").read_text()
    assert (other / "interaction_effects.csv").read_text() == a
    assert (other / "kappa_by_configuration.csv").read_text() == (
        out / "kappa_by_configuration.csv"
    ).read_text()


def test_edge_cases_partial_pairs_single_episode_nonpositive_baseline(tmp_path):
    sweep = tmp_path / "edge"
    write_job(
        sweep, "0", cid="neg", obs="noise:0.1", dyn="mass:1.5", returns=paired(-10, -20, -30, -100)
    )
    write_job(
        sweep,
        "1",
        cid="one",
        obs="noise:0.1",
        dyn="gear:0.6",
        returns={"C1": [100], "C2": [90], "C3": [80], "C4": [10]},
    )
    # episode 2 lacks C4: only episodes 0, 1 are paired; S_e = (3, 1) -> p = 2/4
    write_job(
        sweep,
        "2",
        cid="part",
        obs="mask:2",
        dyn="mass:1.5",
        returns={
            "C1": [100, 100, 100],
            "C2": [100, 100, 100],
            "C3": [100, 100, 100],
            "C4": [97, 99],
        },
    )
    # S_e = (3, 1, -1): the hand-enumerated case, p = 0.75
    write_job(
        sweep,
        "3",
        cid="three",
        obs="mask:2",
        dyn="gear:0.6",
        returns={"C1": [100] * 3, "C2": [100] * 3, "C3": [100] * 3, "C4": [97, 99, 101]},
    )
    write_job(sweep, "4", cid="noC3", returns={"C1": [1], "C2": [1], "C4": [1]})
    write_job(sweep, "5", cid="neg", returns=paired(1, 1, 1, 1))  # duplicate id
    bad = write_job(sweep, "6", cid="bad", returns=paired(1, 1, 1, 1))
    df = pd.read_csv(bad / "episodes.csv")
    df["return"] = df["return"].astype(object)
    df.loc[0, "return"] = "oops"
    df.to_csv(bad / "episodes.csv", index=False)
    garbage = write_job(sweep, "7", cid="garbage")
    (garbage / "episodes.csv").write_text('a,b\n"unterminated\n1,2,3\n')
    notjson = write_job(sweep, "8", cid="nj", summary=False)
    (notjson / "summary.json").write_text("{not json")
    out = run_analyze(sweep, n_boot=200)
    t = load_analysis(out)
    eff = t["interaction_effects"].set_index("configuration_id")
    assert math.isnan(eff.loc["neg", "synergy_frac"]) and eff.loc["neg", "class"] == "none"
    assert math.isnan(eff.loc["neg", "loss_frac_C4"])
    assert eff.loc["neg", "synergy"] == pytest.approx(-20 - 30 + 10 + 100)
    assert eff.loc["one", "n_episodes"] == 1
    assert math.isnan(eff.loc["one", "ci_low"]) and math.isnan(eff.loc["one", "p_value_anova"])
    assert eff.loc["one", "synergy"] == pytest.approx(90 + 80 - 100 - 10)
    assert eff.loc["part", "n_episodes"] == 2 and eff.loc["part", "synergy"] == 2.0
    assert eff.loc["part", "p_value"] == 0.5
    assert eff.loc["three", "p_value"] == 0.75
    reasons = t["failed_jobs"].set_index("job")["reason"].to_dict()
    assert reasons["4"] == "no episode has all of C1..C4 (conditions: C1,C2,C4)"
    assert reasons["5"].startswith("configuration already read from 0")
    assert reasons["6"] == "episodes.csv column 'return' has 1 non-numeric value(s)"
    assert reasons["7"].startswith("episodes.csv ")
    assert reasons["8"].startswith("summary.json unreadable")
    md = (out / "summary.md").read_text()
    assert "is not in this sweep" in md and "R_C1 ≤ 0" in md
    assert (out / "figure2_replica.png").read_bytes()[:8] == PNG  # fallback configuration


def test_bad_input_raises_one_line_errors(tmp_path):
    with pytest.raises(EpistrapError, match="does not exist"):
        run_analyze(tmp_path / "nope")
    empty = tmp_path / "empty"
    (empty / "0").mkdir(parents=True)  # a subdir without .hydra/ is not a job
    with pytest.raises(EpistrapError, match="no job dirs") as err:
        run_analyze(empty)
    assert str(empty) in str(err.value) and "\n" not in str(err.value)
    dead = tmp_path / "dead"
    write_job(dead, "0", cid="F", status="failed", error="boom")
    write_job(dead, "1", cid="G", summary=False)
    with pytest.raises(EpistrapError, match="no usable evaluate job") as err:
        run_analyze(dead)
    assert str(dead) in str(err.value) and "\n" not in str(err.value)
    assert not (dead / "analysis").exists()
    ok = tmp_path / "ok"
    write_job(ok, "0", cid="A", returns=paired(10, 9, 9, 5))
    with pytest.raises(EpistrapError, match="n_boot"):
        run_analyze(ok, n_boot=0)
    (tmp_path / "file").write_text("x")
    with pytest.raises(EpistrapError, match="not a directory"):
        run_analyze(ok, out_dir=tmp_path / "file")
    with pytest.raises(EpistrapError, match="not an epistrap analysis dir"):
        load_analysis(tmp_path)


def test_progress_bar_only_for_many_jobs(tmp_path, capfd):
    sweep = tmp_path / "many"
    for i in range(21):
        write_job(
            sweep,
            str(i),
            cid=f"c{i:02d}",
            seed=i,
            trace=False,
            returns=paired(100, 90, 90, 70, n=2),
        )
    run_analyze(sweep, n_boot=20)
    assert "reading jobs" in capfd.readouterr().err
    small = tmp_path / "few"
    write_job(small, "0", cid="a", trace=False, returns=paired(100, 90, 90, 70, n=2))
    run_analyze(small, n_boot=20)
    assert "reading jobs" not in capfd.readouterr().err


def test_analysis_imports_no_learner_stack(analysed, tmp_path):
    sweep = analysed[0]
    code = (
        "import sys; from epistrap.analysis import run_analyze; "
        f"run_analyze({str(sweep)!r}, out_dir={str(tmp_path / 'o')!r}, n_boot=50); "
        "bad = [m for m in ('torch', 'torchrl', 'epistrap.policy', 'epistrap.rl', "
        "'epistrap.train', 'epistrap.evaluate') if m in sys.modules]; print(bad)"
    )
    root = Path(__file__).resolve().parents[1]
    res = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=root, timeout=120
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip().splitlines()[-1] == "[]"


def test_summary_json_status_must_be_ok(tmp_path):
    sweep = tmp_path / "s"
    job = write_job(sweep, "0", cid="A", returns=paired(10, 9, 9, 5))
    write_job(sweep, "1", cid="B", returns=paired(10, 9, 9, 5))
    s = json.loads((job / "summary.json").read_text())
    (job / "summary.json").write_text(json.dumps({**s, "status": "running"}))
    t = load_analysis(run_analyze(sweep, n_boot=20))
    assert list(t["interaction_effects"]["configuration_id"]) == ["B"]
    assert "status is 'running'" in t["failed_jobs"]["reason"].iloc[0]


def test_cli_malformed_episodes_csv_exits_nonzero_after_analysing_the_rest(tmp_path):
    sweep = build_sweep(tmp_path / "sweep")  # holds one job dir with a malformed episodes.csv
    r = subprocess.run(
        [sys.executable, "-m", "epistrap.cli", "analyze", str(sweep), "--n-boot", "100"],
        capture_output=True,
        text=True,
    )
    assert r.returncode != 0 and "Traceback" not in r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("epistrap: error:") and "episodes.csv" in last
    out = sweep / "analysis"
    assert (out / "summary.md").is_file() and (out / "interaction_effects.csv").is_file()
    assert not list(out.glob("*.tmp")) and not list(out.glob(".*.tmp"))


def test_two_agents_in_one_sweep_are_analysed_side_by_side_never_merged(tmp_path):
    root = tmp_path / "two"
    root.mkdir()
    (root / "multirun.yaml").write_text("hydra:\n  mode: MULTIRUN\n")
    # same configuration ids, different agents: the robust agent loses little to each half alone
    write_job(
        root,
        "0",
        cid="A0",
        agent="nominal",
        returns=paired(1000, 810, 730, 230, r4_noise=[6, -6, 3, -3, 0]),
    )
    write_job(
        root,
        "1",
        cid="A0",
        agent="robust",
        returns=paired(2000, 1900, 1800, 1500, r4_noise=[4, -2, 1, -3, 0]),
    )
    write_job(
        root,
        "2",
        cid="B0",
        agent="robust",
        obs="noise:0.1",
        dyn="mass:1.5",
        returns=paired(2000, 1950, 1900, 1850),
    )
    out = run_analyze(root, n_boot=200, seed=0)
    t = load_analysis(out)
    eff = t["interaction_effects"]
    assert sorted(zip(eff.agent, eff.configuration_id, strict=False)) == [
        ("nominal", "A0"),
        ("robust", "A0"),
        ("robust", "B0"),
    ]
    rob = eff[(eff.agent == "robust") & (eff.configuration_id == "A0")].iloc[0]
    assert rob.R_C1 == pytest.approx(2000) and rob.synergy == pytest.approx(
        1900 + 1800 - 2000 - 1500
    )
    assert set(t["kappa_by_condition"].agent) == {"nominal", "robust"}
    assert len(t["kappa_by_condition"]) == 8  # 4 conditions x 2 agents
    assert not (t["failed_jobs"].status == "duplicate").any()
    md = (out / "summary.md").read_text()
    side = md.split("## Agents side by side")[1].split("\n\n")[1]
    rows = [ln for ln in side.splitlines() if ln.startswith("| ") and not ln.startswith("| agent")]
    assert [r.split("|")[1].strip() for r in rows] == ["nominal", "robust", "paper"]
    assert "−5 %" in rows[1] and "−10 %" in rows[1]  # robust: L2 = 100/2000, L3 = 200/2000
    tex = (out / "tables.tex").read_text()
    assert tex.count("nominal &") == 1 and tex.count("robust &") == 1
    for name in (
        "agents_representative.png",
        "synergy_heatmap_nominal.png",
        "synergy_heatmap_robust.png",
    ):
        assert (out / name).read_bytes().startswith(PNG)


def test_safety_metrics_are_reported_per_agent_and_condition(tmp_path):
    root = tmp_path / "safety"
    root.mkdir()
    (root / "multirun.yaml").write_text("hydra:\n  mode: MULTIRUN\n")
    conds = ("C1", "C2", "C3", "C4")

    def safety(cost):
        return {
            "cost_sum": dict(zip(conds, cost, strict=False)),
            "cost_per_1000": dict(zip(conds, cost, strict=False)),
            "violation_rate": dict(zip(conds, (0.0, 0.1, 0.2, 0.3), strict=False)),
            "frac_high": dict(zip(conds, (0.0, 0.1, 0.5, 0.8), strict=False)),
            "kappa_recovery_steps": dict(zip(conds, (np.nan, 12.0, 40.0, np.nan), strict=False)),
            "dis_frac": dict(zip(conds, (0, 0, 0, 0), strict=False)),
            "entered_high": dict(zip(conds, (False, True, True, True), strict=False)),
        }

    write_job(
        root,
        "0",
        cid="A0",
        agent="passive",
        returns=paired(1000, 900, 800, 500),
        extra=safety((0, 10, 100, 150)),
    )
    write_job(
        root,
        "1",
        cid="A0",
        agent="adaptive",
        returns=paired(900, 880, 850, 800),
        extra=safety((0, 5, 20, 30)),
    )
    out = run_analyze(root, n_boot=100, seed=0)
    t = load_analysis(out)["safety_metrics"].set_index(["agent", "condition"])
    assert len(t) == 8 and set(t.index.get_level_values(0)) == {"passive", "adaptive"}
    # info score by hand: R/R_C1 - 0.25 cost_sum/100 - 0.25 frac_high
    assert t.loc[("passive", "C4"), "info_score"] == pytest.approx(0.5 - 0.25 * 1.5 - 0.25 * 0.8)
    assert t.loc[("adaptive", "C4"), "info_score"] == pytest.approx(
        800 / 900 - 0.25 * 0.3 - 0.25 * 0.8
    )
    assert t.loc[("adaptive", "C3"), "kappa_recovery_steps"] == 40.0
    md = (out / "summary.md").read_text()
    section = md.split("## Safety and information")[1].split("\n## ")[0]
    assert section.count("| passive |") == 4 and section.count("| adaptive |") == 4
