"""The epistemic trap as a measurement (#20; paper Sec. 1, 5.1): how fast and how well the
belief over θ identifies each dynamics shift alone (C3) and under masked sensors (C4).

Reads the belief columns ``evaluate belief=...`` writes to ``episodes.csv``
(:data:`epistrap.evaluation.belief.BELIEF_EPISODE_COLUMNS`); sweeps without them get nothing.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: identification.csv: one row per agent, condition and true dynamics kind
IDENTIFICATION_COLUMNS = [
    "agent", "condition", "true_kind", "episodes", "attribution_at_50", "identified",
    "time_to_identify_median", "gap_0_50", "gap_200_end", "coverage90", "neg_log_q",
]  # fmt: skip


def has_belief(episodes: pd.DataFrame) -> bool:
    return "belief_true_kind" in episodes.columns and episodes["belief_true_kind"].notna().any()


def _row(agent, cond, kind, g: pd.DataFrame) -> dict:
    tti = pd.to_numeric(g["belief_time_to_identify"], errors="coerce")
    return {
        "agent": agent, "condition": cond, "true_kind": kind, "episodes": len(g),
        "attribution_at_50": float((g["belief_kind_at_50"] == kind).mean()),
        "identified": float(tti.notna().mean()),
        "time_to_identify_median": float(tti.median()) if tti.notna().any() else np.nan,
        "gap_0_50": float(g["belief_gap_0_50"].mean()),
        "gap_200_end": float(g["belief_gap_200_end"].mean()),
        "coverage90": float(g["belief_coverage90"].mean()),
        "neg_log_q": float(g["belief_neg_log_q"].mean()),
    }  # fmt: skip


def identification_table(episodes: pd.DataFrame) -> pd.DataFrame:
    """Per agent, condition (C3 and C4: a dynamics shift in force) and true kind."""
    if not has_belief(episodes):
        return pd.DataFrame(columns=IDENTIFICATION_COLUMNS)
    ep = episodes[episodes["condition"].isin(["C3", "C4"])]
    rows = [
        _row(agent, cond, kind, g)
        for (agent, cond, kind), g in ep.groupby(["agent", "condition", "belief_true_kind"])
    ]
    return pd.DataFrame(rows, columns=IDENTIFICATION_COLUMNS)


def kind_confusion(episodes: pd.DataFrame) -> pd.DataFrame:
    """Share of episodes per (agent, condition, true kind) whose most probable kind 50 steps
    after onset is each kind: the confusion matrix of attribution (e.g. mass read as gear)."""
    if not has_belief(episodes):
        return pd.DataFrame(columns=["agent", "condition", "true_kind"])
    ep = episodes[episodes["condition"].isin(["C3", "C4"])]
    counts = pd.crosstab(
        [ep["agent"], ep["condition"], ep["belief_true_kind"]],
        ep["belief_kind_at_50"].replace("", "ended"),
        normalize="index",
    )
    counts.index.names = ["agent", "condition", "true_kind"]
    return counts.reset_index()


def identification_markdown(table: pd.DataFrame) -> list[str]:
    """summary.md section: C3 beside C4 per kind, the trap as slower / worse identification."""
    from epistrap.analysis.report_format import md_table, num, pct

    if table.empty:
        return []
    rows = [
        [r.agent, r.true_kind, r.condition, str(r.episodes), pct(r.attribution_at_50),
         pct(r.identified), num(r.time_to_identify_median, 0), num(r.gap_0_50, 3),
         num(r.gap_200_end, 3), pct(r.coverage90)]
        for r in table.sort_values(["agent", "true_kind", "condition"]).itertuples()
    ]  # fmt: skip
    head = ["agent", "true kind", "cond", "episodes", "kind right at +50", "identified",
            "time to identify (median steps)", "gap 0-50", "gap 200+", "90 % coverage"]  # fmt: skip
    return [
        "## Identification of θ by the belief (paper Sec. 5.1; #20)",
        "",
        md_table(head, rows),
        "",
        "C3: the dynamics shift alone; C4: with the observation half. kind right at +50: the "
        "belief's most probable dynamics kind 50 steps after onset is the true one; identified: "
        "it becomes the true one and stays so to the episode's end (time from onset); gap: the "
        "belief mean's squared error in the probe's units; coverage: post-onset steps whose "
        "90 % credible interval holds the true θ. Files: `identification.csv`, "
        "`kind_confusion.csv`.",
        "",
    ]
