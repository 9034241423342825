"""summary.md: one agent's sweep beside the paper's numbers (Sec. 1.2, Figure 2 caption), its κ
validity section, and several agents side by side. Markdown pipe tables, written by hand."""

from __future__ import annotations

import pandas as pd

from epistrap.analysis.effects import MEANINGFUL_FRAC, REPRESENTATIVE
from epistrap.analysis.report_format import (
    AGENT_HEADER,
    KAPPA_HEADER,
    PAPER_AGENT_ROW,
    PAPER_REP_LINE,
    agent_row,
    headline_rows,
    kappa_rows,
    md_table,
    num,
    pct,
    pval,
    rep_line,
)

TOP_HEADER = [
    "configuration",
    "obs half",
    "dyn half",
    "seed",
    "L2",
    "L3",
    "additive",
    "observed L4",
    "S (units)",
    "S 95 % CI",
    "p sign-flip",
    "p ANOVA",
    "class",
]

DEFINITIONS = (
    "R_k: mean return under Ck over paired episodes (same episode index in C1..C4). "
    "L_k = R_C1 − R_k; additive prediction L2 + L3; synergy S = L4 − (L2 + L3) = mean "
    f"of S_e = R2_e + R3_e − R1_e − R4_e. Meaningful: S > {100 * MEANINGFUL_FRAC:g} % of "
    "R_C1; marginal: 0 < S ≤ 5 %; else none (and none when R_C1 ≤ 0). CI: BCa "
    "bootstrap of mean S_e over episodes. p sign-flip: two-sided paired sign-flip "
    "test of mean S_e ≠ 0 (exact for ≤ 16 episodes, else 10 000 Monte Carlo flips). "
    "p ANOVA: interaction term of OLS return ~ C(po) * C(dyn)."
)


def summary_markdown(
    sweep_dir,
    h: dict,
    rep: dict | None,
    effects: pd.DataFrame,
    by_cond: pd.DataFrame,
    rep_kappa: dict | None,
    failed: pd.DataFrame,
    n_job_dirs: int,
    notes: list[str],
    n_boot: int,
    seed: int,
    agent: str | None = None,
    validity: tuple | None = None,
    sections: list[str] = (),
) -> str:
    """One agent's summary.md: headline vs the paper, top synergies, κ by condition, κ validity
    (``validity``: the arguments of :func:`validity_markdown`), the extra ``sections`` (lines,
    e.g. safety and information), failed jobs, notes, definitions."""
    parts = _header_lines(sweep_dir, h, failed, n_job_dirs, n_boot, seed, agent)
    parts += [md_table(["metric", "this sweep", "paper"], headline_rows(h, rep)), ""]
    parts += _representative_lines(rep) + _nonpositive_lines(h)
    parts += _top_synergy_lines(effects) + _kappa_lines(by_cond, rep_kappa)
    parts += validity_markdown(*validity) if validity is not None else []
    parts += list(sections)
    parts += _failed_lines(failed)
    if notes:
        parts += ["## Notes", ""] + [f"- {n}" for n in notes] + [""]
    parts += ["## Definitions", "", DEFINITIONS, ""]
    return "\n".join(parts)


def _header_lines(sweep_dir, h, failed, n_job_dirs, n_boot, seed, agent) -> list[str]:
    """Title, job counts, and the super-additivity heading (its table follows)."""
    return [
        f"# epistrap analysis of `{sweep_dir}`" + (f" (agent `{agent}`)" if agent else ""),
        "",
        f"Job dirs found: {n_job_dirs}; configurations analysed: {h['n_configurations']} "
        f"(complete); failed/missing entries: {len(failed)} in {failed['job'].nunique()} "
        f"job dir(s). Bootstrap resamples: {n_boot}; seed: {seed}.",
        "",
        "## Super-additivity (paper Sec. 1.2)",
        "",
    ]


def _representative_lines(rep: dict | None) -> list[str]:
    obs, dyn = REPRESENTATIVE
    if rep is None:
        return [f"Representative configuration (`{obs}` × `{dyn}`) is not in this sweep.", ""]
    return [
        f"Representative configuration: `{obs}` × `{dyn}` on {rep['env']}, "
        f"averaged over seeds {rep['seeds']} ({rep['n_episodes']} paired episodes): "
        f"**{rep_line(rep)}** (paper: {PAPER_REP_LINE}).",
        "",
    ]


def _nonpositive_lines(h: dict) -> list[str]:
    if not h["n_r1_nonpositive"]:
        return []
    return [
        f"{h['n_r1_nonpositive']} configuration(s) have R_C1 ≤ 0: their shares of "
        "baseline are undefined (NaN) and they are classed `none`.",
        "",
    ]


def _top_synergy_lines(effects: pd.DataFrame) -> list[str]:
    """The ten configurations of largest synergy share."""
    top = effects.sort_values("synergy_frac", ascending=False, na_position="last").head(10)
    rows = [
        [
            r["configuration_id"],
            r["observation_stressor"] or "none",
            r["dynamics_stressor"] or "none",
            str(r["seed"]),
            pct(r["loss_frac_C2"], 1),
            pct(r["loss_frac_C3"], 1),
            pct(r["additive_frac"], 1),
            pct(r["loss_frac_C4"], 1),
            num(r["synergy"]),
            f"[{num(r['ci_low'])}, {num(r['ci_high'])}]",
            pval(r["p_value"]),
            pval(r["p_value_anova"]),
            r["class"],
        ]
        for r in top.to_dict("records")
    ]
    return [
        "### Configurations by synergy (top 10; all in `interaction_effects.csv`)",
        "",
        md_table(TOP_HEADER, rows),
        "",
    ]


def _kappa_lines(by_cond: pd.DataFrame, rep_kappa: dict | None) -> list[str]:
    return [
        "## κ by condition (paper Figure 2B)",
        "",
        md_table(KAPPA_HEADER, kappa_rows(by_cond, rep_kappa)),
        "",
        "Occupancy: share of traced steps with t ≥ onset in each regime (trace.csv).",
        "",
    ]


def _failed_lines(failed: pd.DataFrame) -> list[str]:
    out = ["## Failed / missing jobs", ""]
    if failed.empty:
        return out + ["None: every job dir produced a usable configuration.", ""]
    rows = [
        [
            r.job,
            r.configuration_id or "?",
            r.status,
            r.reason,
            f"`{r.overrides}`" if r.overrides else "",
        ]
        for r in failed.itertuples(index=False)
    ]
    return out + [md_table(["job", "configuration", "status", "reason", "overrides"], rows), ""]


# --------------------------------------------------------------- κ validity
def validity_markdown(summary: pd.DataFrame, harm: dict, k: int) -> list[str]:
    """The "κ validity" section: detection, false alarms and harm (kappa_validity.csv)."""
    out = ["## κ validity (kappa_validity.csv)", ""]
    if summary is None or summary.empty:
        return out + ["No traced episodes in this sweep: no validity metrics.", ""]
    first = summary.iloc[0]
    out += [_validity_table(summary, k), "", _false_alarm_line(first, harm), ""]
    if "cusum_auroc_median" in summary.columns:
        out += _cusum_lines(summary, first)
    return out


def _validity_table(summary: pd.DataFrame, k: int) -> str:
    rows = [
        [
            r["condition"],
            str(int(r["configurations"])),
            num(r["auroc_median"]),
            num(r["auroc_min"]),
            num(r["median_delay"], 0),
            pct(r["detection_rate"]),
        ]
        for _, r in summary.iterrows()
    ]
    header = [
        "condition",
        "configs",
        "AUROC vs C1 (median)",
        "AUROC (min)",
        f"median detection delay (steps; κ ≥ τ_low for {k} steps)",
        "detection rate",
    ]
    return md_table(header, rows)


def _false_alarm_line(first: pd.Series, harm: dict) -> str:
    """C1 false alarms (from the first row: the same in every row) and the κ-vs-harm ρ."""
    return (
        "C1 false alarms (post-onset traced steps): "
        f"{pct(first['c1_frac_above_low'], 1)} above τ_low, "
        f"{pct(first['c1_frac_above_high'], 1)} above τ_high, "
        f"{num(first['c1_alarms_per_1000'], 1)} alarms "
        "per 1000 steps. Harm: Spearman ρ of configuration-mean κ vs loss fraction over "
        f"{harm['n']} (configuration, condition) pairs = {num(harm['spearman_rho'])} "
        f"(p {pval(harm['spearman_p'])})."
    )


def _cusum_lines(summary: pd.DataFrame, first: pd.Series) -> list[str]:
    """The change-point baseline beside κ (columns ``cusum_*``)."""
    rows = [
        [
            r["condition"],
            num(r["cusum_auroc_median"]),
            num(r["cusum_median_delay"], 0),
            pct(r["cusum_detection_rate"]),
        ]
        for _, r in summary.iterrows()
    ]
    header = [
        "condition",
        "AUROC vs C1 (median)",
        "median delay to first alarm (steps)",
        "detection rate",
    ]
    return [
        "Change-point baseline: one-sided CUSUM on the unclipped z-score of MSE_t (drift 0.5, "
        "threshold 5; `epistrap.analysis.validity.cusum`):",
        "",
        md_table(header, rows),
        "",
        "CUSUM false alarms in C1: "
        f"{num(first['c1_cusum_alarms_per_1000'], 1)} per 1000 post-onset steps.",
        "",
    ]


# --------------------------------------------------------------- several agents
def agents_markdown(
    sweep_dir,
    results: dict,
    failed: pd.DataFrame,
    n_job_dirs: int,
    notes: list[str],
    n_boot: int,
    seed: int,
    sections: list[str] = (),
) -> str:
    """Agents side by side and beside the paper, the extra ``sections`` (lines: safety and
    information, across training seeds), then each agent's own full summary."""
    parts = [
        f"# epistrap analysis of `{sweep_dir}`: {len(results)} agents",
        "",
        f"Job dirs found: {n_job_dirs}; agents: {', '.join(f'`{a}`' for a in results)}. "
        "Each agent's "
        "configurations are analysed on their own (never merged). Representative case: "
        f"`{REPRESENTATIVE[0]}` × `{REPRESENTATIVE[1]}`, losses as shares of the agent's own R_C1.",
        "",
        "## Agents side by side (paper Sec. 1.2)",
        "",
        md_table(AGENT_HEADER, [agent_row(a, r) for a, r in results.items()] + [PAPER_AGENT_ROW]),
        "",
        "Figures: `agents_representative.png`, `synergy_heatmap_<agent>.png`, "
        "`figure2_replica_<agent>.png`.",
        "",
        *sections,
    ]
    for a, r in results.items():
        text = summary_markdown(
            sweep_dir,
            r["h"],
            r["rep"],
            r["effects"],
            r["by_cond"],
            r["rep_kappa"],
            failed,
            n_job_dirs,
            notes,
            n_boot,
            seed,
            agent=a,
            validity=(
                r["validity_summary"],
                r["harm"],
                int(r["validity"]["k"].iloc[0]) if len(r["validity"]) else 5,
            ),
        )
        parts += ["#" + line if line.startswith("#") else line for line in text.splitlines()] + [""]
    return "\n".join(parts)
