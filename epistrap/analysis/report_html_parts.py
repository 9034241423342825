"""The pieces ``report.html`` is made of (:mod:`epistrap.analysis.report_html`): the analysis
dir's files read on demand (:class:`AnalysisFiles`), figures as ``data:`` URIs, tables whose
cells carry their sort values. The sections (:mod:`~epistrap.analysis.report_html_sections`)
and the page build on these."""

from __future__ import annotations

import base64
import html
import io
import json
from pathlib import Path

import pandas as pd

from epistrap.utils import EpistrapError

REPORT_FILE = "report.html"
PROVENANCE_FILE = "provenance.json"
CLIP_FILE = "clip.gif"
#: per agent: the traced episode of Figure 2 (configuration_id, episode, job dir)
REPRESENTATIVE_FILE = "representative.json"
#: why a clip is missing, written by the command that tried to render it (one line)
CLIP_NOTE_FILE = "clip_note.txt"

_STR_COLUMNS = {
    "agent": str, "configuration_id": str, "env": str, "observation_stressor": str,
    "dynamics_stressor": str, "class": str, "condition": str, "job": str, "status": str,
    "reason": str, "suite": str, "overrides": str, "family": str, "family_x": str,
    "family_y": str, "metric": str, "true_kind": str, "seeds": str, "agents": str,
    "per_seed": str,
}  # fmt: skip


#: the tables with one block per agent; an analysis from before agents were named has one
_PER_AGENT = ("interaction_effects", "leaderboard", "safety_metrics", "kappa_validity")
UNNAMED_AGENT = "agent"


class AnalysisFiles:
    """The files of one analysis dir, read on demand (a missing optional file is ``None``)."""

    def __init__(self, out_dir: Path, max_width: int | None = None):
        self.dir, self.max_width = Path(out_dir), max_width
        if not (self.dir / "interaction_effects.csv").is_file():
            raise EpistrapError(
                f"{self.dir} is not an epistrap analysis dir (no interaction_effects.csv); "
                "run `epistrap analyze SWEEP_DIR` first"
            )

    def csv(self, name: str) -> pd.DataFrame | None:
        """``NAME.csv`` as a DataFrame (string columns kept as strings), or None if absent."""
        path = self.dir / f"{name}.csv"
        if not path.is_file():
            return None
        try:
            df = pd.read_csv(path, dtype=_STR_COLUMNS, keep_default_na=False, na_values=[""])
        except pd.errors.EmptyDataError:
            return pd.DataFrame()
        for col in set(_STR_COLUMNS) & set(df.columns):
            df[col] = df[col].fillna("")
        if "agent" not in df.columns and name in _PER_AGENT:  # analyses older than `agent`
            df.insert(0, "agent", UNNAMED_AGENT)
        return df

    def has(self, name: str) -> bool:
        return (self.dir / name).is_file()

    def json(self, name: str) -> dict | None:
        path = self.dir / name
        if not path.is_file():
            return None
        try:
            return json.loads(path.read_text())
        except (OSError, ValueError):
            return None

    def text(self, name: str) -> str | None:
        path = self.dir / name
        return path.read_text(errors="replace") if path.is_file() else None

    def image(self, name: str) -> str | None:
        """``data:`` URI of the figure ``name`` in the dir (downsampled to ``max_width``)."""
        path = self.dir / name
        return png_uri(path.read_bytes(), self.max_width) if path.is_file() else None


def png_uri(data: bytes, max_width: int | None = None) -> str:
    """A PNG (or GIF, kept as it is) as a ``data:`` URI. With ``max_width`` the PNG is resized
    to at most that width and stored with a 64-colour palette (Pillow, which matplotlib
    brings): plots have few colours, and the committed reports stay a few hundred kB."""
    if data[:6] in (b"GIF87a", b"GIF89a"):
        return "data:image/gif;base64," + base64.b64encode(data).decode()
    if max_width:
        from PIL import Image

        img = Image.open(io.BytesIO(data)).convert("RGB")
        if img.width > max_width:
            img = img.resize((max_width, round(img.height * max_width / img.width)), Image.LANCZOS)
        buf = io.BytesIO()
        img.quantize(colors=64).save(buf, format="PNG", optimize=True)
        data = buf.getvalue()
    return "data:image/png;base64," + base64.b64encode(data).decode()


def figure(uri: str, alt: str, caption: str = "") -> str:
    cap = f"<figcaption>{html.escape(caption)}</figcaption>" if caption else ""
    return f'<figure><img src="{uri}" alt="{html.escape(alt)}">{cap}</figure>'


def section(anchor: str, title: str, body: str) -> str:
    return (
        f'<section id="{anchor}" data-section="{anchor}"><h2>{html.escape(title)}</h2>'
        f"{body}</section>"
    )


def table(
    header: list[str],
    rows: list[list],
    sortable: bool = False,
    table_id: str = "",
    fold_after: int = 40,
) -> str:
    """An HTML table; a cell is a string or ``(text, sort_value)`` — sort_value goes into
    ``data-v`` so a sortable table orders numbers as numbers. Over ``fold_after`` rows it is
    folded into a ``<details>`` the reader opens."""
    attrs = (f' id="{table_id}"' if table_id else "") + (' class="sortable"' if sortable else "")
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = []
    for row in rows:
        cells = []
        for c in row:
            text, value = c if isinstance(c, tuple) else (c, None)
            dv = "" if value is None else f' data-v="{html.escape(str(value))}"'
            text = html.escape(str(text))
            if " [" in text:  # a CI goes on its own smaller line: the table stays narrow
                value_text, ci = text.split(" [", 1)
                text = f"{value_text}<br><small>[{ci}</small>"
            cells.append(f"<td{dv}>{text}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    out = f"<table{attrs}><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"
    if len(rows) > fold_after:  # a long table folds: the page stays readable top to bottom
        return f"<details><summary>{len(rows)} rows (click to show)</summary>{out}</details>"
    return out
