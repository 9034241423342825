"""κ validity metrics on hand-built traces with known answers."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from analysis_fixtures import build_sweep

from epistrap.analysis import load_analysis, run_analyze
from epistrap.analysis.validity import (
    auroc,
    detection_delay,
    false_alarms,
    harm_correlation,
    kappa_validity,
)


def test_auroc_known_values():
    assert auroc([2, 3, 4], [0, 1]) == 1.0
    assert auroc([0, 1], [2, 3, 4]) == 0.0
    assert auroc([1, 1], [1, 1]) == 0.5  # ties count half
    assert auroc([0, 2], [1]) == 0.5 and auroc([1, 3], [0, 2]) == pytest.approx(0.75)
    assert np.isnan(auroc([], [1.0]))


def test_detection_delay_needs_k_consecutive_steps_after_onset():
    t = np.arange(20)
    k = np.zeros(20)
    k[5:8] = 0.9  # before onset: ignored
    k[12] = 0.9  # one step only: no detection with k=3
    k[14:18] = 0.9
    assert detection_delay(k, t, onset=10, tau_low=0.2, k=3) == 4.0
    assert detection_delay(k, t, onset=10, tau_low=0.2, k=1) == 2.0
    assert np.isnan(detection_delay(k, t, onset=10, tau_low=0.2, k=5))
    assert (
        detection_delay(k[::-1].copy()[::-1], t[::-1].copy()[::-1], 10, 0.2, 3) == 4.0
    )  # order-free


def test_false_alarms_counts_steps_and_rising_edges():
    k = np.array([0.0, 0.3, 0.3, 0.0, 0.6, 0.0, 0.0, 0.0, 0.0, 0.0])
    fa = false_alarms(k, tau_low=0.2, tau_high=0.5)
    assert fa["c1_frac_above_low"] == pytest.approx(0.3) and fa[
        "c1_frac_above_high"
    ] == pytest.approx(0.1)
    assert fa["c1_alarms_per_1000"] == pytest.approx(200.0)  # 2 alarms in 10 steps
    # per episode: an episode that starts above counts once; NaN steps do not glue episodes
    two = false_alarms(
        [np.array([0.3, 0.3]), np.array([0.3, np.nan, 0.3])], tau_low=0.2, tau_high=0.5
    )
    assert two["c1_frac_above_low"] == 1.0 and two["c1_alarms_per_1000"] == pytest.approx(
        1000.0 * 3 / 4
    )


def test_kappa_validity_per_configuration_and_condition():
    rows = []
    for t in range(60):
        rows.append(dict(configuration_id="a", condition="C1", episode=0, t=t, kappa=0.05))
        rows.append(
            dict(configuration_id="a", condition="C2", episode=0, t=t, kappa=0.05)
        )  # invisible
        rows.append(
            dict(
                configuration_id="a", condition="C3", episode=0, t=t, kappa=0.9 if t >= 27 else 0.05
            )
        )
        rows.append(
            dict(
                configuration_id="a", condition="C4", episode=0, t=t, kappa=0.9 if t >= 20 else 0.05
            )
        )
    meta = pd.DataFrame([dict(configuration_id="a", onset=20, tau_low=0.2, tau_high=0.5)])
    v = kappa_validity(pd.DataFrame(rows), meta, k=5).set_index("condition")
    assert v.loc["C4", "auroc"] == 1.0 and v.loc["C4", "median_delay"] == 0.0
    assert v.loc["C3", "median_delay"] == 7.0 and v.loc["C3", "auroc"] == pytest.approx(
        0.5 + 0.5 * 33 / 40
    )
    assert (
        v.loc["C2", "auroc"] == 0.5
        and np.isnan(v.loc["C2", "median_delay"])
        and v.loc["C2", "detection_rate"] == 0
    )
    assert v.loc["C2", "c1_frac_above_low"] == 0.0 and v.loc["C3", "n_steps"] == 40


def test_harm_correlation_is_spearman_of_kappa_vs_loss():
    eff = pd.DataFrame(
        {
            "configuration_id": ["a", "b"],
            "loss_frac_C2": [0.1, 0.2],
            "loss_frac_C3": [0.3, 0.5],
            "loss_frac_C4": [0.6, 0.9],
        }
    )
    cfg = pd.DataFrame(
        {
            "configuration_id": ["a"] * 3 + ["b"] * 3,
            "condition": ["C2", "C3", "C4"] * 2,
            "kappa_mean": [0.1, 0.2, 0.4, 0.15, 0.3, 0.5],
        }
    )
    h = harm_correlation(eff, cfg)
    assert h["n"] == 6 and h["spearman_rho"] == pytest.approx(1.0)


def test_analyze_writes_kappa_validity(tmp_path):
    out = run_analyze(build_sweep(tmp_path / "s"), n_boot=50, seed=0, k=3)
    t = load_analysis(out)
    v = t["kappa_validity"]
    assert set(v.condition) == {"C2", "C3", "C4"} and set(v.agent) == {"nominal"}
    # the fixtures' traces: C1 always 0.05 (low), C3 0.3 from onset, C4 0.3 then 0.9 -> detected
    # at 0
    c4 = v[v.condition == "C4"]
    assert (
        (c4.median_delay == 0).all()
        and (c4.auroc == 1.0).all()
        and (v.c1_frac_above_low == 0).all()
    )
    md = (out / "summary.md").read_text()
    assert "## κ validity" in md and "κ ≥ τ_low for 3 steps" in md
    assert (out / "kappa_vs_loss.png").read_bytes()[:4] == b"\x89PNG"


# ---- change-point baseline: CUSUM on the unclipped z-score stream ----
def test_cusum_statistic_alarm_and_restart_by_hand():
    from epistrap.analysis.validity import cusum

    g, alarm = cusum([0.0, 0.0, 6.0, 0.0, np.nan, 1.0], drift=0.5, threshold=5.0)
    assert g.tolist() == [0.0, 0.0, 5.5, 0.0, 0.0, 0.5]  # 6 - 0.5 = 5.5 > 5: alarm, then restart
    assert alarm.tolist() == [False, False, True, False, False, False]
    g, alarm = cusum(np.ones(12), drift=0.5, threshold=5.0)  # +0.5 per step: 5.5 after 11 steps
    assert np.flatnonzero(alarm).tolist() == [10]


def test_kappa_validity_adds_cusum_columns_from_z_theta():
    onset, rows = 10, []
    for cond, z_post in (("C1", 0.0), ("C3", 2.0)):
        for t in range(30):
            z = z_post if t >= onset else 0.0
            rows.append(
                dict(configuration_id="cfg", condition=cond, episode=0, t=t, kappa=0.0, z_theta=z)
            )
    trace = pd.DataFrame(rows)
    trace = pd.concat(
        [
            trace,
            trace[trace.condition == "C1"].assign(condition="C2"),
            trace[trace.condition == "C1"].assign(condition="C4"),
        ]
    )
    meta = pd.DataFrame([dict(configuration_id="cfg", onset=onset, tau_low=0.2, tau_high=0.5)])
    v = kappa_validity(trace, meta).set_index("condition")
    # C3: g = 1.5, 3, 4.5, 6 > 5 on the 4th post-onset step -> delay 3; detected in the one episode
    assert v.loc["C3", "cusum_median_delay"] == 3.0 and v.loc["C3", "cusum_detection_rate"] == 1.0
    assert v.loc["C3", "cusum_auroc"] > 0.9 and v.loc["C2", "cusum_auroc"] == pytest.approx(0.5)
    assert v.loc["C3", "c1_cusum_alarms_per_1000"] == 0.0 and np.isnan(
        v.loc["C2", "cusum_median_delay"]
    )
    # without z_theta (older traces) the columns are absent, the rest unchanged
    old = kappa_validity(trace.drop(columns="z_theta"), meta)
    assert "cusum_auroc" not in old.columns and len(old) == 3
