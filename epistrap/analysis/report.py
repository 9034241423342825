"""summary.md and tables.tex: our sweep beside the paper's numbers (Sec. 1.2, Figure 2 caption).

Tables are written by hand (Markdown pipes; booktabs LaTeX) so no templating package is needed.
This module is the one place to import them from; the code lives by concern in
:mod:`~epistrap.analysis.report_format` (cell formatting, ``md_table``, the rows Markdown and
LaTeX share), :mod:`~epistrap.analysis.report_summary` (summary.md: one agent, κ validity,
several agents), :mod:`~epistrap.analysis.report_seeds` (the across-training-seeds section) and
:mod:`~epistrap.analysis.report_tex` (tables.tex).
"""

from __future__ import annotations

from epistrap.analysis.report_format import (
    AGENT_HEADER,
    KAPPA_HEADER,
    PAPER,
    PAPER_AGENT_ROW,
    PAPER_REP_LINE,
    agent_row,
    change,
    headline_rows,
    kappa_rows,
    md_table,
    num,
    pct,
    pval,
    rep_line,
)
from epistrap.analysis.report_seeds import seed_markdown
from epistrap.analysis.report_summary import agents_markdown, summary_markdown, validity_markdown
from epistrap.analysis.report_tex import agents_tex, tables_tex, tex_escape

__all__ = [
    "AGENT_HEADER",
    "KAPPA_HEADER",
    "PAPER",
    "PAPER_AGENT_ROW",
    "PAPER_REP_LINE",
    "agent_row",
    "agents_markdown",
    "agents_tex",
    "change",
    "headline_rows",
    "kappa_rows",
    "md_table",
    "num",
    "pct",
    "pval",
    "rep_line",
    "seed_markdown",
    "summary_markdown",
    "tables_tex",
    "tex_escape",
    "validity_markdown",
]
