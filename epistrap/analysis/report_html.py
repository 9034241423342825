"""``report.html``: one self-contained page a person opens from any analysis dir (#38).

The page reads nothing but the analysis dir's own files — the CSVs ``epistrap analyze`` wrote
(one source for every number), its PNG figures, ``provenance.json`` and an optional
``clip.gif`` — and embeds every figure as a ``data:`` URI, so it works mailed or opened from
disk with no network. Each section (:mod:`epistrap.analysis.report_html_sections`) is present
only when its data is; a section without data is left out, not drawn empty. The leaderboard
sorts when a column header is clicked (a few lines of inline script, no library).

``max_width`` re-encodes every embedded figure at most that many pixels wide (the committed
reports under ``docs/reports/`` use it to stay small); ``None`` embeds the files as they are.
"""

from __future__ import annotations

import html
from pathlib import Path

from epistrap.analysis.report_html_parts import (
    CLIP_FILE,
    CLIP_NOTE_FILE,
    PROVENANCE_FILE,
    REPORT_FILE,
    REPRESENTATIVE_FILE,
    AnalysisFiles,
    section,
)
from epistrap.utils import atomic_write_text

__all__ = ["CLIP_FILE", "CLIP_NOTE_FILE", "PROVENANCE_FILE", "REPORT_FILE",
           "REPRESENTATIVE_FILE", "render_page", "write_report"]  # fmt: skip

_CSS = """
body{font:14px/1.45 system-ui,sans-serif;margin:0 auto;max-width:1100px;padding:1em 2em;color:#222}
h1{font-size:1.5em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.6em 0;font-size:13px}
th,td{border:1px solid #ddd;padding:3px 7px;text-align:right}th{background:#f3f3f3}
td:first-child,th:first-child{text-align:left}
table.sortable th{cursor:pointer}table.sortable th[aria-sort]::after{content:" \\2195"}
figure{margin:.8em 0}figure img{max-width:100%;border:1px solid #eee}
.grid{display:flex;flex-wrap:wrap;gap:.5em}.grid figure{flex:1 1 32%;max-width:33%;margin:0}
td small{color:#666;white-space:nowrap}details summary{cursor:pointer;color:#135}
figcaption,.note{color:#555;font-size:12.5px}nav a{margin-right:1em}
pre{background:#f7f7f7;padding:.6em;overflow-x:auto;font-size:12px}
"""

# Sort a table by the clicked header: numbers by data-v, text otherwise; click again reverses.
_JS = """
document.querySelectorAll('table.sortable').forEach(function (t) {
  t.querySelectorAll('th').forEach(function (th, i) {
    th.addEventListener('click', function () {
      var asc = th.getAttribute('aria-sort') !== 'ascending';
      t.querySelectorAll('th').forEach(function (h) { h.removeAttribute('aria-sort'); });
      th.setAttribute('aria-sort', asc ? 'ascending' : 'descending');
      var body = t.tBodies[0], rows = Array.prototype.slice.call(body.rows);
      function key(r) {
        var c = r.cells[i], v = c.getAttribute('data-v');
        if (v !== null && v !== '' && !isNaN(+v)) return +v;
        return c.textContent;
      }
      rows.sort(function (a, b) {
        var x = key(a), y = key(b);
        var d = (typeof x === 'number' && typeof y === 'number') ? x - y
              : String(x).localeCompare(String(y));
        return asc ? d : -d;
      });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
});
"""


def render_page(title: str, sections: list[tuple[str, str, str]]) -> str:
    """The whole page: a title, a table of contents and the ``(anchor, title, body)`` sections."""
    nav = "".join(f'<a href="#{a}">{html.escape(t)}</a>' for a, t, _ in sections)
    body = "".join(section(a, t, b) for a, t, b in sections)
    return (
        '<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">'
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
        f"<h1>{html.escape(title)}</h1><nav>{nav}</nav>{body}<script>{_JS}</script>"
        "</body></html>"
    )


def write_report(
    out_dir: str | Path, max_width: int | None = None, path: str | Path | None = None
) -> Path:
    """Build ``report.html`` from the analysis dir ``out_dir`` (written atomically to ``path``,
    default ``out_dir/report.html``); returns its path."""
    from epistrap.analysis.report_html_sections import SECTIONS

    files = AnalysisFiles(Path(out_dir), max_width)
    sections = []
    for anchor, title, build in SECTIONS:
        try:
            body = build(files)
        except Exception as e:  # noqa: BLE001 - one odd file must not cost the whole page
            why = f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}"
            body = f'<p class="note error">this section could not be built: {html.escape(why)}</p>'
        if body:
            sections.append((anchor, title, body))
    prov = files.json(PROVENANCE_FILE) or {}
    here = files.dir.resolve()
    name = Path(prov.get("sweep_dir") or (here.parent if here.name == "analysis" else here)).name
    page = render_page(f"epistrap report: {name}", sections)
    target = Path(path) if path is not None else files.dir / REPORT_FILE
    atomic_write_text(target, page)
    return target
