"""The sections of ``report.html`` (:mod:`epistrap.analysis.report_html`), in page order.

Each builder takes the analysis dir's :class:`~epistrap.analysis.report_html.AnalysisFiles` and
returns the section's HTML, or ``""`` when the dir has no data for it (the page then leaves the
section out). Numbers come from the CSVs the analysis wrote, figures from its PNGs or are drawn
here from those same CSVs (the synergy heatmaps, the identification bars).
"""

from __future__ import annotations

import html

import numpy as np
import pandas as pd

from epistrap.analysis.effects import MEANINGFUL_FRAC
from epistrap.analysis.report_format import PAPER
from epistrap.analysis.report_html_parts import (
    CLIP_FILE,
    CLIP_NOTE_FILE,
    PROVENANCE_FILE,
    AnalysisFiles,
    figure,
    png_uri,
    table,
)


def _finite(x) -> bool:
    try:
        return bool(np.isfinite(float(x)))
    except (TypeError, ValueError):
        return False


def _pct(x, digits: int = 0) -> str:
    return f"{100 * float(x):.{digits}f} %" if _finite(x) else "n/a"


def _num(x, digits: int = 0) -> str:
    return f"{float(x):,.{digits}f}" if _finite(x) else "n/a"


def _ci(row, col: str, fmt=_pct) -> tuple[str, float | None]:
    """``value [low, high]`` of ``col`` with its ``_ci_low`` / ``_ci_high`` columns."""
    v = row.get(col)
    lo, hi = row.get(f"{col}_ci_low"), row.get(f"{col}_ci_high")
    text = fmt(v)
    if _finite(lo) and _finite(hi):
        text += f" [{fmt(lo)}, {fmt(hi)}]"
    return text, (float(v) if _finite(v) else None)


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score 95 % interval of a share k / n (configurations that are meaningful)."""
    if n == 0:
        return float("nan"), float("nan")
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def _agents(effects: pd.DataFrame) -> list[str]:
    return list(dict.fromkeys(effects["agent"])) if "agent" in effects else [""]


def _falls(files: AnalysisFiles) -> dict[tuple[str, str], float]:
    """(agent, condition) -> share of episodes that fell (safety_metrics.csv)."""
    s = files.csv("safety_metrics")
    if s is None or s.empty or "fell" not in s:
        return {}
    return {(r["agent"], r["condition"]): r["fell"] for _, r in s.iterrows()}


def _is_paper_grid(effects: pd.DataFrame, agent: str) -> bool:
    rows = effects[effects["agent"] == agent]
    return len(rows) == PAPER["n_configurations"] and set(rows["env"]) == {"walker2d"}


def headline(files: AnalysisFiles) -> str:
    """Per agent: R_C1, L2/L3/L4, S with CIs, the meaningfully super-additive share, falls."""
    effects = files.csv("interaction_effects")
    board = files.csv("leaderboard")
    if effects is None or effects.empty:
        return ""
    falls = _falls(files)
    by_agent = {}
    if board is not None and not board.empty:
        by_agent = {a: g.iloc[0] for a, g in board.groupby("agent", sort=False) if len(g) == 1}
    rows, paper = [], False
    for agent in _agents(effects):
        cls = effects.loc[effects["agent"] == agent, "class"]
        k, n = int((cls == "meaningful").sum()), int(len(cls))
        lo, hi = wilson(k, n)
        b = by_agent.get(agent, {})
        r_c1 = b.get("R_C1", effects.loc[effects["agent"] == agent, "R_C1"].mean())
        share = (f"{_pct(k / n if n else np.nan)} [{_pct(lo)}, {_pct(hi)}]", k / n if n else None)
        rows.append([
            agent, (_num(r_c1), r_c1), (_pct(falls.get((agent, "C1"))), falls.get((agent, "C1"))),
            *[_ci(b, m) if len(b) else ("n/a", None) for m in ("L2", "L3", "L4", "S")],
            share, (_pct(falls.get((agent, "C4"))), falls.get((agent, "C4"))), str(n),
        ])  # fmt: skip
        paper = paper or _is_paper_grid(effects, agent)
    if paper:
        dash = ["—"] * 6
        rows.append(["paper (Sec. 1.2)", *dash, _pct(PAPER["frac_meaningful"]), "—",
                     str(PAPER["n_configurations"])])  # fmt: skip
    head = ["agent", "R_C1", "falls C1", "L2", "L3", "L4", "S", "meaningfully super-additive",
            "falls C4", "configurations"]  # fmt: skip
    note = (
        "L2, L3, L4: loss of C2 (observation half), C3 (dynamics half), C4 (both) as a share "
        "of the configuration's R_C1; S = L4 − (L2 + L3) (paper Eq. 1), bootstrap 95 % CIs over "
        "configurations (leaderboard.csv). Meaningfully super-additive: the configuration's "
        f"S above {100 * MEANINGFUL_FRAC:.0f} % of its R_C1 (the paper's threshold), the share "
        "of configurations with its Wilson 95 % interval "
        "(interaction_effects.csv, column class). Falls: share of episodes that end in a fall "
        "(safety_metrics.csv)."
    )
    return (
        table(head, rows, sortable=True, table_id="headline-table") + f'<p class="note">{note}</p>'
    )


def heatmaps(files: AnalysisFiles) -> str:
    """The synergy heatmap per agent (observation x dynamics halves), drawn from
    interaction_effects.csv."""
    from epistrap.analysis import plots

    effects = files.csv("interaction_effects")
    if effects is None or effects.empty or effects["synergy_frac"].notna().sum() == 0:
        return ""
    figs = []
    for agent in _agents(effects):
        rows = effects[effects["agent"] == agent]
        png = plots.synergy_heatmap(rows, title_prefix=f"{agent}: ")
        figs.append(figure(png_uri(png, files.max_width), f"synergy heatmap {agent}"))
    cls = "grid" if len(figs) > 1 else ""
    return f'<div class="{cls}">{"".join(figs)}</div>'


_BOARD_COLUMNS = [("R_C1", _num), ("L2", _pct), ("L3", _pct), ("L4", _pct), ("S", _pct),
                  ("kappa_auroc_C4", lambda x: _num(x, 3)),
                  ("info_score_C4", lambda x: _num(x, 3))]  # fmt: skip


def leaderboard(files: AnalysisFiles) -> str:
    """The leaderboard as a sortable table (click a header), with its figure."""
    board = files.csv("leaderboard")
    if board is None or board.empty:
        return ""
    falls = _falls(files)
    rows = []
    for _, r in board.iterrows():
        cells = [
            r["agent"],
            r.get("suite", ""),
            (str(r["n_configurations"]), r["n_configurations"]),
        ]
        for col, fmt in _BOARD_COLUMNS:
            if f"{col}_ci_low" in board:
                cells.append(_ci(r, col, fmt))
            else:
                cells.append((fmt(r.get(col)), r.get(col) if _finite(r.get(col)) else None))
        f4 = falls.get((r["agent"], "C4")) if r.get("suite", "none") == "none" else None
        cells.append((_pct(f4), f4))
        rows.append(cells)
    head = ["agent", "suite", "configurations", *[c for c, _ in _BOARD_COLUMNS], "falls C4"]
    out = table(head, rows, sortable=True, table_id="leaderboard-table")
    out += '<p class="note">Click a column header to sort (again to reverse). Falls C4 only for rows over the whole sweep (suite none).</p>'  # noqa: E501
    uri = files.image("leaderboard.png")
    return out + (figure(uri, "leaderboard", "observed L4 per suite level, 95 % CI") if uri else "")


def safety(files: AnalysisFiles) -> str:
    """Return and falls per agent and condition (safety_metrics.csv)."""
    s = files.csv("safety_metrics")
    if s is None or s.empty:
        return ""
    conds = sorted(set(s["condition"]))
    rows = []
    for agent, g in s.groupby("agent", sort=False):
        g = g.set_index("condition")
        cells = [agent]
        for c in conds:
            r = g.loc[c] if c in g.index else {}
            cells += [
                (_num(r.get("return")), r.get("return")),
                (_pct(r.get("fell")), r.get("fell")),
            ]
        rows.append(cells)
    head = ["agent"] + [f"{c} {what}" for c in conds for what in ("return", "falls")]
    return table(head, rows, sortable=True, table_id="safety-table")


def figure2(files: AnalysisFiles) -> str:
    """Figure 2 (velocity, κ and the τ bands around onset) for the representative case."""
    names = sorted(p.name for p in files.dir.glob("figure2_replica_*.png"))
    names = names or (["figure2_replica.png"] if files.has("figure2_replica.png") else [])
    if files.has("agents_representative.png"):
        names = ["agents_representative.png", *names]
    figs = [figure(files.image(n), n, n.removesuffix(".png")) for n in names]
    if len(figs) > 2:  # the comparison first, full width; the per-agent replicas in a grid
        return figs[0] + f'<div class="grid">{"".join(figs[1:])}</div>'
    return "".join(figs)


def clip(files: AnalysisFiles) -> str:
    """C1 and C4 of the representative episode side by side around the onset (clip.gif)."""
    if files.has(CLIP_FILE):
        return figure(files.image(CLIP_FILE), "clip C1 | C4",
                      "left: C1; right: C4 — same episode seed, around the onset")  # fmt: skip
    note = (files.text(CLIP_NOTE_FILE) or "").strip().splitlines()
    why = note[0] if note else "no clip rendered for this analysis (epistrap analyze --clip)"
    return f'<p class="note" id="clip-note">{html.escape(why)}</p>'


def identification(files: AnalysisFiles) -> str:
    """How the belief names θ after onset, C3 (dynamics alone) against C4 (with the mask)."""
    ident = files.csv("identification")
    if ident is None or ident.empty:
        return ""
    from epistrap.analysis.report_html_figures import identification_bars

    def cell(v, fmt=_pct):
        return fmt(v), v

    rows = [
        [r.agent, r.true_kind, r.condition, str(r.episodes), cell(r.attribution_at_50),
         cell(r.identified), cell(r.time_to_identify_median, _num),
         cell(r.gap_0_50, lambda x: _num(x, 3)), cell(r.gap_200_end, lambda x: _num(x, 3))]
        for r in ident.sort_values(["agent", "true_kind", "condition"]).itertuples()
    ]  # fmt: skip
    head = ["agent", "true kind", "condition", "episodes", "kind right at +50", "identified",
            "time to identify (median steps)", "gap 0-50", "gap 200+"]  # fmt: skip
    png = identification_bars(ident)
    return figure(png_uri(png, files.max_width), "identification") + table(
        head, rows, sortable=True
    )


def seeds(files: AnalysisFiles) -> str:
    """Across training seeds: each family's mean and IQM with CIs, probability of improvement."""
    agg = files.csv("seed_aggregates")
    if agg is None or agg.empty:
        return ""
    metrics = list(dict.fromkeys(agg["metric"]))
    fmt = {m: (_num if m.startswith("R_") else _pct if m.endswith("frac") or m == "meaningful"
               else (lambda x: _num(x, 3))) for m in metrics}  # fmt: skip
    rows = []
    for fam, g in agg.groupby("family", sort=False):
        g = g.set_index("metric")
        cells = [fam, str(g["n_seeds"].iloc[0])]
        for m in metrics:
            r = g.loc[m] if m in g.index else {}
            cells.append(_ci(r, "mean", fmt[m]) if len(r) else ("n/a", None))
        rows.append(cells)
    out = table(
        ["family", "seeds", *metrics], rows, sortable=True, table_id="seed-aggregates-table"
    )
    out += '<p class="note">Mean over training seeds with a stratified bootstrap 95 % CI (seed_aggregates.csv).</p>'  # noqa: E501
    poi = files.csv("probability_of_improvement")
    if poi is not None and not poi.empty:
        prow = [[r.family_x, r.family_y, r.metric, (_pct(r.p_improvement), r.p_improvement),
                 f"[{_pct(r.ci_low)}, {_pct(r.ci_high)}]", str(r.n_configurations)]
                for r in poi.itertuples()]  # fmt: skip
        out += "<h3>Probability of improvement (x better than y)</h3>"
        out += table(["x", "y", "metric", "P(x better)", "95 % CI", "configurations"], prow, True)
    return out


def failed_jobs(files: AnalysisFiles) -> str:
    failed = files.csv("failed_jobs")
    if failed is None or failed.empty:
        return ""
    rows = [[r.get("job", ""), r.get("configuration_id", ""), r.get("status", ""),
             r.get("reason", "")] for _, r in failed.iterrows()]  # fmt: skip
    return table(["job", "configuration", "status", "reason"], rows, table_id="failed-jobs-table")


def provenance(files: AnalysisFiles) -> str:
    """The command, config hash, versions, machine and date the analysis recorded; an analysis
    dir's README.md (how a committed result was made) beside them."""
    prov = files.json(PROVENANCE_FILE)
    notes = files.text("README.md")
    out = ""
    if prov:
        rows = [[k, v if isinstance(v, str) else ", ".join(f"{a} {b}" for a, b in v.items())
                 if isinstance(v, dict) else str(v)] for k, v in prov.items()]  # fmt: skip
        out += table(["field", "value"], rows, table_id="provenance-table")
    if notes:
        out += f"<h3>README.md of this dir</h3><pre>{html.escape(notes)}</pre>"
    return out


#: (anchor, title, builder) in page order
SECTIONS = [
    ("headline", "Headline", headline),
    ("heatmaps", "Synergy per configuration", heatmaps),
    ("leaderboard", "Leaderboard", leaderboard),
    ("safety", "Return and falls per condition", safety),
    ("figure2", "Figure 2: the representative case", figure2),
    ("clip", "Clip of the representative episode", clip),
    ("identification", "Identification of θ by the belief", identification),
    ("seeds", "Across training seeds", seeds),
    ("failed", "Failed jobs", failed_jobs),
    ("provenance", "Provenance", provenance),
]
