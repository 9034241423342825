"""Cell formatting and the rows that summary.md and tables.tex share (the paper's numbers beside
ours): what :mod:`epistrap.analysis.report_summary` and :mod:`epistrap.analysis.report_tex`
build their tables from."""

from __future__ import annotations

import numpy as np
import pandas as pd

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


def rep_line(rep: dict) -> str:
    """The representative configuration's four losses, as :data:`PAPER_REP_LINE` writes them."""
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
            ["representative: losses", rep_line(rep), PAPER_REP_LINE],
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
    """One agent's cells under :data:`AGENT_HEADER` (``r``: its analysis results)."""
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
