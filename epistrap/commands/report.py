"""``epistrap report ANALYSIS_DIR``: (re)build ``report.html`` from an analysis dir's files
(:func:`epistrap.analysis.report_html.write_report`); ``--screenshot`` also opens it in headless
Chromium, checks it (:func:`epistrap.analysis.report_browser.check_report`) and writes a
screenshot."""

from __future__ import annotations

import textwrap
from pathlib import Path


def main(argv):
    args = parser().parse_args(argv)
    from epistrap.analysis.report_html import write_report
    from epistrap.utils import EpistrapError

    if args.max_width is not None and args.max_width < 16:
        raise EpistrapError(f"--max-width must be at least 16 pixels, got {args.max_width}")
    path = write_report(args.analysis_dir, max_width=args.max_width, path=args.out)
    size = path.stat().st_size
    print(f"epistrap report: {args.analysis_dir} -> {path} ({size / 1e6:.2f} MB)")
    if args.screenshot:
        _check(path, Path(args.screenshot), args.section)


def _check(path: Path, shot: Path, section: str | None) -> None:
    from epistrap.analysis.report_browser import check_report
    from epistrap.utils import EpistrapError

    if not shot.parent.is_dir():
        raise EpistrapError(f"--screenshot {shot}: directory {shot.parent} does not exist")
    found = check_report(path, shot, section=section)
    broken = [alt for alt, complete, width in found["images"] if not complete or width == 0]
    if found["console_errors"]:
        raise EpistrapError(f"{path}: console error in Chromium: {found['console_errors'][0]}")
    if broken:
        raise EpistrapError(f"{path}: {len(broken)} image(s) not decoded, first {broken[0]!r}")
    print(f"  checked in Chromium: {len(found['images'])} images decoded, no console errors, "
          f"sections {', '.join(found['sections'])}; screenshot {shot}")  # fmt: skip


def parser():
    import argparse

    p = argparse.ArgumentParser(
        prog="epistrap report",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=textwrap.dedent(
            """\
            report.html from an analysis dir (what `epistrap analyze` wrote): one self-contained
            page, figures embedded, no network: headline, synergy heatmaps, sortable
            leaderboard, falls per condition, Figure 2, the clip, the belief's identification,
            seed aggregates, failed jobs, provenance — each section only where its data is.
            `epistrap analyze` and `epistrap multirun` write it already; this rebuilds it (for
            an older analysis dir, or smaller with --max-width)."""
        ),
        epilog="example: epistrap report outputs/quick/sweep/analysis --max-width 640",
    )
    p.add_argument("analysis_dir", metavar="ANALYSIS_DIR", help="an `epistrap analyze` output dir")
    p.add_argument("--out", metavar="FILE", default=None,
                   help="where to write (default ANALYSIS_DIR/report.html)")  # fmt: skip
    p.add_argument(
        "--max-width", metavar="PX", type=int, default=None,
        help="downsample embedded figures to at most PX wide (a smaller file)",
    )  # fmt: skip
    p.add_argument(
        "--screenshot", metavar="PNG", default=None,
        help="open the page in headless Chromium, check it, write a screenshot",
    )  # fmt: skip
    p.add_argument(
        "--section", metavar="ID", default=None,
        help="screenshot only this section (e.g. leaderboard; default the whole page)",
    )  # fmt: skip
    return p
