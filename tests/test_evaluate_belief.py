"""The belief over θ in the evaluator (#20): columns, trace summary, κ from the belief.

Uses an *untrained* Walker2d belief (random weights, the shipped recipe's architecture): these
tests check the plumbing — what is written, what is read — not the belief's accuracy, which
benchmarks/belief/ measures on the shipped one."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest
import torch

from epistrap.compose import compose_config
from epistrap.evaluation.belief import BELIEF_EPISODE_COLUMNS

warnings.filterwarnings("ignore")
TINY = ["+stressor=combined", "stressor.onset=10", "episodes=2", "trace_episodes=1",
        "env.max_episode_steps=70", "kappa.t_pre=30", "kappa.epochs=5", "progress=false",
        "kappa_cache=none"]  # fmt: skip


@pytest.fixture(scope="module")
def belief_path(tmp_path_factory):
    from epistrap.belief.model import save_belief
    from epistrap.rl.belief_train import build_net, make_spec

    cfg = compose_config("train_belief", ["belief.residuals=false"])
    torch.manual_seed(0)
    net = build_net(cfg, make_spec(cfg))
    path = tmp_path_factory.mktemp("belief") / "belief.pt"
    save_belief(net, path, {"config": {}, "trained": {}})
    return path


def _run(tmp_path, overrides):
    from epistrap.evaluate import evaluate_frames

    cfg = compose_config("evaluate", [*TINY, *overrides])
    summary, eps, trace = evaluate_frames(cfg, tmp_path)
    return summary, eps, trace


def test_belief_columns_and_trace_summary(tmp_path, belief_path):
    _, eps, trace = _run(tmp_path, ["belief=walker2d", f"belief.checkpoint={belief_path}"])
    assert all(c in eps.columns for c in BELIEF_EPISODE_COLUMNS)
    on_disk = pd.read_csv(tmp_path / "episodes.csv")
    assert list(on_disk.columns[-len(BELIEF_EPISODE_COLUMNS) :]) == list(BELIEF_EPISODE_COLUMNS)
    # the true kind comes from the privileged θ: C1/C2 nominal, C3/C4 the 1-step delay
    kinds = eps.groupby("condition")["belief_true_kind"].first().to_dict()
    assert kinds == {"C1": "nominal", "C2": "nominal", "C3": "action_delay", "C4": "action_delay"}
    assert (
        eps["belief_coverage90"].between(0, 1).all() and np.isfinite(eps["belief_neg_log_q"]).all()
    )
    assert {"belief_p_nominal", "belief_kind", "belief_masked_max"} <= set(trace.columns)
    assert trace["belief_p_nominal"].between(0, 1).all()


def test_without_belief_nothing_changes_in_the_columns(tmp_path):
    from epistrap.contracts import EPISODE_WRITTEN, TRACE_WRITTEN

    _, eps, trace = _run(tmp_path, [])
    assert tuple(eps.columns) == EPISODE_WRITTEN
    assert tuple(trace.columns) == ("agent", *TRACE_WRITTEN)


def test_measured_sigma_s_is_not_told_the_delay(tmp_path, belief_path):
    """kappa.sigma_s=measured: σ_s comes from the belief's heads, so C3's told 0.3 (c_τ·1 step)
    is gone; sigma_theta_source=belief: σ_θ = 1 - P(nominal) of the trace's belief columns."""
    from epistrap.belief.metrics import measured_sigma_s_inputs  # noqa: F401 (the formula)

    over = ["belief=walker2d", f"belief.checkpoint={belief_path}", "kappa.sigma_s=measured",
            "kappa.sigma_theta_source=belief"]  # fmt: skip
    _, _, trace = _run(tmp_path, over)
    c3 = trace[(trace.condition == "C3") & (trace.t >= 10)]
    assert not np.allclose(c3["sigma_s"], 0.3)  # the told value under a 1-step delay
    np.testing.assert_allclose(trace["sigma_theta"], 1 - trace["belief_p_nominal"], atol=1e-9)
    np.testing.assert_allclose(trace["kappa"], trace["sigma_theta"] + trace["sigma_s"], atol=1e-9)
    told, _, _ = _run(tmp_path / "told", [])
    assert told["sigma_s_post_onset"]["C3"] == pytest.approx(0.3)


@pytest.mark.parametrize(
    "over, msg",
    [
        (["kappa.sigma_s=measured"], "kappa.sigma_s=measured: reads the belief"),
        (["kappa.sigma_theta_source=belief"], "kappa.sigma_theta_source=belief: reads"),
        (["kappa.sigma_s=guessed", "belief=walker2d"], "kappa.sigma_s='guessed': expected one"),
    ],
)
def test_belief_kappa_bad_values_are_one_line(tmp_path, over, msg):
    from epistrap.utils import EpistrapError

    with pytest.raises(EpistrapError, match=msg):
        _run(tmp_path, over)
    assert not (tmp_path / "episodes.csv").exists()


def test_identification_table_by_hand():
    from epistrap.analysis.identification import identification_table, kind_confusion

    ep = pd.DataFrame({
        "agent": "a", "condition": ["C3", "C3", "C3", "C4", "C1"],
        "belief_true_kind": ["mass", "mass", "mass", "mass", "nominal"],
        "belief_kind_at_50": ["mass", "gear", "mass", "gear", "nominal"],
        "belief_time_to_identify": [10.0, np.nan, 30.0, np.nan, 0.0],
        "belief_gap_0_50": [0.1, 0.3, 0.2, 0.4, 0.0], "belief_gap_200_end": 0.0,
        "belief_coverage90": 0.9, "belief_neg_log_q": 1.0,
    })  # fmt: skip
    t = identification_table(ep).set_index("condition")
    assert list(t.index) == ["C3", "C4"]  # C1 has no shift in force
    c3 = t.loc["C3"]
    assert c3.episodes == 3 and c3.attribution_at_50 == pytest.approx(2 / 3)
    assert c3.identified == pytest.approx(2 / 3) and c3.time_to_identify_median == 20.0
    assert c3.gap_0_50 == pytest.approx(0.2) and t.loc["C4"].attribution_at_50 == 0.0
    conf = kind_confusion(ep).set_index(["condition"])
    assert conf.loc["C3", "gear"] == pytest.approx(1 / 3) and conf.loc["C4", "gear"] == 1.0


def test_analyze_writes_the_identification_table(tmp_path, belief_path):
    from epistrap.analysis import run_analyze

    job = tmp_path / "sweep" / "0"
    (job / ".hydra").mkdir(parents=True)
    (job / ".hydra" / "overrides.yaml").write_text("- seed=0\n")
    _run(job, ["belief=walker2d", f"belief.checkpoint={belief_path}"])
    out = run_analyze(tmp_path / "sweep", n_boot=20)
    ident = pd.read_csv(out / "identification.csv")
    assert set(ident.condition) == {"C3", "C4"} and set(ident.true_kind) == {"action_delay"}
    assert "## Identification of θ by the belief" in (out / "summary.md").read_text()
    assert (out / "kind_confusion.csv").is_file()
