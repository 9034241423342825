"""summary.md and tables.tex: our sweep beside the paper's numbers (Sec. 1.2, Figure 2 caption).

Tables are written by hand (Markdown pipes; booktabs LaTeX) so no templating package is needed.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from epistrap.analysis.effects import MEANINGFUL_FRAC, REPRESENTATIVE

#: the paper's figures (Sec. 1.2 and the Figure 2 note)
PAPER = dict(
    n_configurations=120,
    frac_meaningful=0.13,
    frac_marginal=0.12,
    frac_meaningful_delay=0.23,
    frac_meaningful_non_delay=0.09,
    worst_frac=0.52,
    rep_po=0.19,
    rep_dyn=0.27,
    rep_additive=0.46,
    rep_observed=0.77,
    rep_p="< 1e-4",
    rep_units=413.19,
)


def pct(x: float, digits: int = 0) -> str:
    return "n/a" if x is None or not np.isfinite(x) else f"{100 * x:.{digits}f} %"


def change(loss_frac: float) -> str:
    """A loss share as the paper writes it: 0.19 -> "−19 %" (a gain prints "+…")."""
    if loss_frac is None or not np.isfinite(loss_frac):
        return "n/a"
    return f"{'−' if loss_frac >= 0 else '+'}{abs(100 * loss_frac):.0f} %"


def pval(p: float) -> str:
    if p is None or not np.isfinite(p):
        return "n/a"
    return "< 1e-4" if p < 1e-4 else f"{p:.3g}"


def num(x: float, digits: int = 2) -> str:
    return "n/a" if x is None or not np.isfinite(x) else f"{x:.{digits}f}"


def md_table(header: list[str], rows: list[list[str]]) -> str:
    esc = [[str(c).replace("|", "\\|") for c in r] for r in [header] + rows]
    lines = ["| " + " | ".join(esc[0]) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in esc[1:]])


def _rep_line(rep: dict) -> str:
    return (
        f"PO alone {change(rep['loss_frac_C2'])}, dynamics alone {change(rep['loss_frac_C3'])}"
        f", additive {change(rep['additive_frac'])}, observed {change(rep['loss_frac_C4'])}"
    )


PAPER_REP_LINE = "PO alone −19 %, dynamics alone −27 %, additive −46 %, observed −77 %"


def headline_rows(h: dict, rep: dict | None) -> list[list[str]]:
    """(metric, ours, paper) rows shared by summary.md and tables.tex."""
    w = h["worst"]
    worst = (
        "n/a"
        if w is None
        else f"{pct(w['synergy_frac'])} ({num(w['synergy'])} units, {w['configuration_id']})"
    )
    rows = [
        ["configurations analysed", str(h["n_configurations"]), str(PAPER["n_configurations"])],
        [
            "meaningful (S > 5 % of R_C1)",
            f"{pct(h['frac_meaningful'])} ({h['n_meaningful']})",
            pct(PAPER["frac_meaningful"]),
        ],
        [
            "marginal (0 < S ≤ 5 %)",
            f"{pct(h['frac_marginal'])} ({h['n_marginal']})",
            pct(PAPER["frac_marginal"]),
        ],
        [
            "meaningful among delay configurations",
            f"{pct(h['frac_meaningful_delay'])} (of {h['n_delay']})",
            pct(PAPER["frac_meaningful_delay"]),
        ],
        [
            "meaningful among non-delay configurations",
            f"{pct(h['frac_meaningful_non_delay'])} (of {h['n_non_delay']})",
            pct(PAPER["frac_meaningful_non_delay"]),
        ],
        ["worst synergy (share of baseline)", worst, pct(PAPER["worst_frac"])],
    ]
    if rep is not None:
        rows += [
            ["representative: losses", _rep_line(rep), PAPER_REP_LINE],
            [
                "representative: C4 interaction p (sign-flip / ANOVA)",
                f"{pval(rep['p_value'])} / {pval(rep['p_value_anova'])}",
                PAPER["rep_p"],
            ],
            [
                "representative: synergy S (return units)",
                f"{num(rep['synergy'])} ({pct(rep['synergy_frac'])})",
                f"{PAPER['rep_units']:.2f}",
            ],
        ]
    return rows


def kappa_rows(by_cond: pd.DataFrame, rep_kappa: dict | None) -> list[list[str]]:
    rows = []
    for _, r in by_cond.iterrows():
        occ = " / ".join(pct(r[f"occupancy_{k}"]) for k in ("low", "transition", "high"))
        rk = "n/a" if not rep_kappa else num(rep_kappa.get(r["condition"], np.nan), 3)
        rows.append(
            [
                r["condition"],
                f"{num(r['kappa_mean'], 3)} [{num(r['kappa_ci_low'], 3)}, "
                f"{num(r['kappa_ci_high'], 3)}]",
                str(int(r["n_episodes"])),
                occ,
                rk,
                num(r["paper_kappa_mean"], 3),
            ]
        )
    return rows


KAPPA_HEADER = [
    "condition",
    "κ mean [95 % CI] (all configurations)",
    "episodes",
    "occupancy low / transition / high",
    "κ representative",
    "κ paper",
]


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
) -> str:
    n_failed_jobs = failed["job"].nunique()
    parts = [
        f"# epistrap analysis of `{sweep_dir}`" + (f" (agent `{agent}`)" if agent else ""),
        "",
        f"Job dirs found: {n_job_dirs}; configurations analysed: {h['n_configurations']} "
        f"(complete); failed/missing entries: {len(failed)} in {n_failed_jobs} job dir(s). "
        f"Bootstrap resamples: {n_boot}; seed: {seed}.",
        "",
        "## Super-additivity (paper Sec. 1.2)",
        "",
        md_table(["metric", "this sweep", "paper"], headline_rows(h, rep)),
        "",
    ]
    obs, dyn = REPRESENTATIVE
    if rep is None:
        parts += [f"Representative configuration (`{obs}` × `{dyn}`) is not in this sweep.", ""]
    else:
        parts += [
            f"Representative configuration: `{obs}` × `{dyn}` on {rep['env']}, "
            f"averaged over seeds {rep['seeds']} ({rep['n_episodes']} paired episodes): "
            f"**{_rep_line(rep)}** (paper: {PAPER_REP_LINE}).",
            "",
        ]
    if h["n_r1_nonpositive"]:
        parts += [
            f"{h['n_r1_nonpositive']} configuration(s) have R_C1 ≤ 0: their shares of "
            "baseline are undefined (NaN) and they are classed `none`.",
            "",
        ]
    top = effects.sort_values("synergy_frac", ascending=False, na_position="last").head(10)
    top_rows = [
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
    parts += [
        "### Configurations by synergy (top 10; all in `interaction_effects.csv`)",
        "",
        md_table(
            [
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
            ],
            top_rows,
        ),
        "",
        "## κ by condition (paper Figure 2B)",
        "",
        md_table(KAPPA_HEADER, kappa_rows(by_cond, rep_kappa)),
        "",
        "Occupancy: share of traced steps with t ≥ onset in each regime (trace.csv).",
        "",
    ]
    parts += validity_markdown(*validity) if validity is not None else []
    parts += ["## Failed / missing jobs", ""]
    if failed.empty:
        parts += ["None: every job dir produced a usable configuration.", ""]
    else:
        parts += [
            md_table(
                ["job", "configuration", "status", "reason", "overrides"],
                [
                    [
                        r.job,
                        r.configuration_id or "?",
                        r.status,
                        r.reason,
                        f"`{r.overrides}`" if r.overrides else "",
                    ]
                    for r in failed.itertuples(index=False)
                ],
            ),
            "",
        ]
    if notes:
        parts += ["## Notes", ""] + [f"- {n}" for n in notes] + [""]
    parts += [
        "## Definitions",
        "",
        "R_k: mean return under Ck over paired episodes (same episode index in C1..C4). "
        "L_k = R_C1 − R_k; additive prediction L2 + L3; synergy S = L4 − (L2 + L3) = mean "
        f"of S_e = R2_e + R3_e − R1_e − R4_e. Meaningful: S > {100 * MEANINGFUL_FRAC:g} % of "
        "R_C1; marginal: 0 < S ≤ 5 %; else none (and none when R_C1 ≤ 0). CI: BCa "
        "bootstrap of mean S_e over episodes. p sign-flip: two-sided paired sign-flip "
        "test of mean S_e ≠ 0 (exact for ≤ 16 episodes, else 10 000 Monte Carlo flips). "
        "p ANOVA: interaction term of OLS return ~ C(po) * C(dyn).",
        "",
    ]
    return "\n".join(parts)


def validity_markdown(summary: pd.DataFrame, harm: dict, k: int) -> list[str]:
    """The "κ validity" section: detection, false alarms and harm (kappa_validity.csv)."""
    out = ["## κ validity (kappa_validity.csv)", ""]
    if summary is None or summary.empty:
        return out + ["No traced episodes in this sweep: no validity metrics.", ""]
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
    first = summary.iloc[0]
    out += [
        md_table(
            [
                "condition",
                "configs",
                "AUROC vs C1 (median)",
                "AUROC (min)",
                f"median detection delay (steps; κ ≥ τ_low for {k} steps)",
                "detection rate",
            ],
            rows,
        ),
        "",
        "C1 false alarms (post-onset traced steps): "
        f"{pct(first['c1_frac_above_low'], 1)} above τ_low, "
        f"{pct(first['c1_frac_above_high'], 1)} above τ_high, "
        f"{num(first['c1_alarms_per_1000'], 1)} alarms "
        "per 1000 steps. Harm: Spearman ρ of configuration-mean κ vs loss fraction over "
        f"{harm['n']} (configuration, condition) pairs = {num(harm['spearman_rho'])} "
        f"(p {pval(harm['spearman_p'])}).",
        "",
    ]
    if "cusum_auroc_median" in summary.columns:
        rows = [
            [
                r["condition"],
                num(r["cusum_auroc_median"]),
                num(r["cusum_median_delay"], 0),
                pct(r["cusum_detection_rate"]),
            ]
            for _, r in summary.iterrows()
        ]
        out += [
            "Change-point baseline: one-sided CUSUM on the unclipped z-score of MSE_t (drift 0.5, "
            "threshold 5; `epistrap.analysis.validity.cusum`):",
            "",
            md_table(
                [
                    "condition",
                    "AUROC vs C1 (median)",
                    "median delay to first alarm (steps)",
                    "detection rate",
                ],
                rows,
            ),
            "",
            "CUSUM false alarms in C1: "
            f"{num(first['c1_cusum_alarms_per_1000'], 1)} per 1000 post-onset steps.",
            "",
        ]
    return out


def tex_escape(s) -> str:
    """Plain text -> LaTeX text mode (specials escaped, κ ≤ − < > as math)."""
    s = str(s).replace("\\", "\x00")
    for a, b in (
        ("&", r"\&"),
        ("%", r"\%"),
        ("$", r"\$"),
        ("#", r"\#"),
        ("_", r"\_"),
        ("{", r"\{"),
        ("}", r"\}"),
        ("~", r"\~{}"),
        ("^", r"\^{}"),
    ):
        s = s.replace(a, b)
    s = s.replace("\x00", r"\textbackslash{}")
    for a, b in (
        ("κ", r"$\kappa$"),
        ("≤", r"$\le$"),
        ("−", "$-$"),
        ("<", "$<$"),
        (">", "$>$"),
        ("×", r"$\times$"),
    ):
        s = s.replace(a, b)
    return s


def _tex_table(
    caption: str, label: str, header: list[str], rows: list[list[str]], align: str
) -> str:
    body = [" & ".join(tex_escape(c) for c in r) + r" \\" for r in rows]
    return "\n".join(
        [
            r"\begin{table}[htbp]",
            r"  \centering",
            r"  \small",
            f"  \\caption{{{caption}}}",
            f"  \\label{{{label}}}",
            f"  \\begin{{tabular}}{{{align}}}",
            r"    \toprule",
            "    " + " & ".join(tex_escape(c) for c in header) + r" \\",
            r"    \midrule",
        ]
        + ["    " + b for b in body]
        + [r"    \bottomrule", r"  \end{tabular}", r"\end{table}", ""]
    )


def tables_tex(h: dict, rep: dict | None, by_cond: pd.DataFrame, rep_kappa: dict | None) -> str:
    """Two booktabs tables (needs ``\\usepackage{booktabs}``)."""
    t1 = _tex_table(
        "Super-additive interaction effects: this sweep vs.\\ the paper (Sec.~1.2).",
        "tab:interaction-effects",
        ["Metric", "This sweep", "Paper"],
        headline_rows(h, rep),
        "p{4.6cm}p{5.4cm}p{4.4cm}",
    )
    t2 = _tex_table(
        "Post-onset $\\kappa$ by condition with bootstrap 95\\,\\% CI and regime "
        "occupancy (Fig.~2B).",
        "tab:kappa-by-condition",
        KAPPA_HEADER,
        kappa_rows(by_cond, rep_kappa),
        "lp{3.6cm}rp{3.4cm}rr",
    )
    return "% generated by `epistrap analyze`; needs \\usepackage{booktabs}\n" + t1 + "\n" + t2


# --------------------------------------------------------------- several agents
AGENT_HEADER = [
    "agent",
    "configs",
    "meaningful",
    "marginal",
    "meaningful delay / non-delay",
    "rep. PO alone",
    "rep. dyn alone",
    "rep. additive",
    "rep. observed",
    "rep. S (units)",
    "rep. S 95 % CI",
    "rep. p sign-flip / ANOVA",
    "worst synergy",
    "κ C1 / C2 / C3 / C4",
]


def agent_row(agent: str, r: dict) -> list[str]:
    h, rep, by_cond = r["h"], r["rep"], r["by_cond"].set_index("condition")
    w = h["worst"]
    kap = " / ".join(num(by_cond["kappa_mean"].get(c, np.nan), 3) for c in ("C1", "C2", "C3", "C4"))
    if rep is not None:
        eff = r["effects"].set_index("configuration_id").loc[rep["configuration_ids"]]
        rep_cells = [
            change(rep["loss_frac_C2"]),
            change(rep["loss_frac_C3"]),
            change(rep["additive_frac"]),
            change(rep["loss_frac_C4"]),
            num(rep["synergy"]),
            f"[{num(eff['ci_low'].mean())}, {num(eff['ci_high'].mean())}] (seed mean)",
            f"{pval(rep['p_value'])} / {pval(rep['p_value_anova'])}",
        ]
    else:
        rep_cells = ["n/a"] * 7
    return [
        agent,
        str(h["n_configurations"]),
        f"{pct(h['frac_meaningful'])} ({h['n_meaningful']})",
        f"{pct(h['frac_marginal'])} ({h['n_marginal']})",
        f"{pct(h['frac_meaningful_delay'])} / {pct(h['frac_meaningful_non_delay'])}",
        *rep_cells,
        "n/a" if w is None else f"{pct(w['synergy_frac'])} ({w['configuration_id']})",
        kap,
    ]


PAPER_AGENT_ROW = [
    "paper",
    "120",
    "13 %",
    "12 %",
    "23 % / 9 %",
    "−19 %",
    "−27 %",
    "−46 %",
    "−77 %",
    "+413.19",
    "n/a",
    "< 1e-4",
    "52 %",
    "0.036 / 0.089 / 0.332 / 0.496",
]


def agents_markdown(
    sweep_dir,
    results: dict,
    failed: pd.DataFrame,
    n_job_dirs: int,
    notes: list[str],
    n_boot: int,
    seed: int,
) -> str:
    """Agents side by side and beside the paper, then each agent's own full summary."""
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


def agents_tex(results: dict) -> str:
    """One row per agent (and the paper's), booktabs."""
    cols = [0, 1, 2, 3, 4, 5, 6, 7, 8, 11]
    rows = [[agent_row(a, r)[i] for i in cols] for a, r in results.items()] + [
        [PAPER_AGENT_ROW[i] for i in cols]
    ]
    t = _tex_table(
        "Super-additivity by agent on one grid (representative: mask:1 × action\\_delay:1).",
        "tab:agents",
        [AGENT_HEADER[i] for i in cols],
        rows,
        "l" + "r" * (len(cols) - 1),
    )
    return "% generated by `epistrap analyze`; needs \\usepackage{booktabs}\n" + t


# --------------------------------------------------------------- across training seeds (#23)
def _seed_cell(x: float, kind: str) -> str:
    return {"share": pct(x, 1), "flag": pct(x, 1), "return": num(x, 0)}.get(kind, num(x, 2))


def seed_markdown(aggregates: pd.DataFrame, poi: pd.DataFrame, n_boot: int, seed: int) -> list[str]:
    """summary.md section of :func:`epistrap.analysis.seeds.seed_section`: per family and
    metric the per-seed values, mean [95 % CI], seed SD and IQM [95 % CI], then the probability
    of improvement of every pair of families (Agarwal et al. 2021)."""
    from epistrap.analysis.seeds import METRICS

    def fmt(metric: str, x: float) -> str:
        return _seed_cell(x, METRICS.get(metric, (None, metric, True, "prob"))[3])

    def ci(r, metric: str, key: str) -> str:
        lo, hi = r[f"{key}_ci_low"], r[f"{key}_ci_high"]
        if not (np.isfinite(lo) and np.isfinite(hi)):
            return fmt(metric, r[key])
        return f"{fmt(metric, r[key])} [{fmt(metric, lo)}, {fmt(metric, hi)}]"

    rows = []
    for r in aggregates.to_dict("records"):
        m = r["metric"]
        per_seed = str(r["per_seed"]).split(";") if isinstance(r["per_seed"], str) else []
        seeds = str(r["seeds"]).split(";") if isinstance(r["seeds"], str) else []
        cells = [f"{s}: {fmt(m, float(v))}" for s, v in zip(seeds, per_seed, strict=False)]
        label = METRICS.get(m, (None, m))[1]
        rows.append(
            [r["family"], label, str(r["n_seeds"]), ", ".join(cells) or "n/a"]
            + [ci(r, m, "mean"), fmt(m, r["sd"]), ci(r, m, "iqm")]
        )
    multi = aggregates.loc[aggregates["n_seeds"] >= 2, "family"].unique()
    out = [
        "## Across training seeds (issue #23; Agarwal et al. 2021)",
        "",
        f"Families with 2 or more training seeds: {', '.join(f'`{f}`' for f in multi)}. "
        "Per seed: the mean over its configurations; mean and SD across seeds; IQM: 25 % "
        "trimmed mean of all (seed, configuration) scores. 95 % CIs: percentile, stratified "
        "by family, resampling seeds and then configurations within each drawn seed "
        f"({n_boot} resamples, seed {seed}); none for a single seed. Files: "
        "`seed_aggregates.csv`, `seed_values.csv`, `probability_of_improvement.csv`.",
        "",
        md_table(
            ["family", "metric", "seeds", "per seed", "mean [95 % CI]", "seed SD", "IQM [95 % CI]"],
            rows,
        ),
        "",
    ]
    return out + _poi_markdown(poi)


def _poi_markdown(poi: pd.DataFrame) -> list[str]:
    from epistrap.analysis.seeds import METRICS

    rows = []
    for r in poi.to_dict("records"):
        lo, hi = r["ci_low"], r["ci_high"]
        band = f" [{num(lo)}, {num(hi)}]" if np.isfinite(lo) and np.isfinite(hi) else ""
        rows.append(
            [
                f"{r['family_x']} vs {r['family_y']}",
                METRICS.get(r["metric"], (None, r["metric"]))[1],
                "higher" if r["higher_is_better"] else "lower",
                f"{r['n_seeds_x']} / {r['n_seeds_y']}",
                str(r["n_configurations"]),
                num(r["p_improvement"]) + band,
            ]
        )
    if not rows:
        return []
    return [
        "### Probability of improvement",
        "",
        "P(X better than Y): per configuration, the share of (seed of X, seed of Y) pairs where "
        "X scores better (ties 1/2), averaged over the configurations both have; 0.5 = no "
        "difference. CI: seeds of X and Y resampled independently (2 or more seeds each).",
        "",
        md_table(
            ["X vs Y", "metric", "better", "seeds X / Y", "configs", "P(X better) [95 % CI]"], rows
        ),
        "",
    ]
