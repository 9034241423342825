"""``epistrap analyze SWEEP_DIR``: tables, statistics and plots
(:func:`epistrap.analysis.run_analyze`)."""

from __future__ import annotations

import textwrap
from pathlib import Path


def main(argv):
    args = parser().parse_args(argv)
    from epistrap.analysis import run_analyze  # after parsing: --help stays fast

    out = run_analyze(args.sweep_dir, args.out, n_boot=args.n_boot, seed=args.seed, k=args.k)
    print(f"epistrap analyze: {args.sweep_dir} -> {out}")
    if args.clip:
        add_clip(out)
    failed = _failed_jobs(out)
    _print_failed(failed)
    print(f"  summary: {out / 'summary.md'}")
    print(f"  report:  {out / 'report.html'}")
    _raise_if_malformed(failed)


def parser():
    """``epistrap analyze``'s argument parser."""
    import argparse

    p = argparse.ArgumentParser(
        prog="epistrap analyze",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=textwrap.dedent(
            """\
            Super-additivity (paper Sec. 1.2) and kappa (Figure 2) of an `epistrap multirun` sweep.
            Reads every job dir (a folder with .hydra/) under SWEEP_DIR; failed or missing jobs
            are listed in failed_jobs.csv and summary.md, never dropped; a partial sweep works.

            writes to OUT (default SWEEP_DIR/analysis): interaction_effects.csv (one row per
            configuration: R_C1..R_C4, losses, additive prediction, synergy, bootstrap CI,
            p-value, class), kappa_by_condition.csv, kappa_by_configuration.csv,
            failed_jobs.csv, kappa_validity.csv (AUROC vs C1, detection delay, C1 false
            alarms per configuration and condition), summary.md, tables.tex, figure2_replica.png,
            synergy_heatmap.png, kappa_by_condition.png, loss_bars.png, kappa_vs_loss.png;
            several agents in one sweep: compared side by side (agents_representative.png,
            synergy_heatmap_<agent>.png), never merged; provenance.json and
            report.html (one self-contained page of all of it; `epistrap report` rebuilds it)"""
        ),
        epilog="example: epistrap analyze multirun/evaluate/paper/2026-01-01_12-00-00",
    )
    p.add_argument(
        "sweep_dir", metavar="SWEEP_DIR", help="the sweep dir `epistrap multirun` printed"
    )
    p.add_argument(
        "--out", metavar="DIR", default=None, help="output dir (default SWEEP_DIR/analysis)"
    )
    p.add_argument(
        "--n-boot",
        metavar="N",
        type=int,
        default=2000,
        help="bootstrap resamples for the CIs (default 2000)",
    )
    p.add_argument(
        "--seed", metavar="S", type=int, default=0, help="bootstrap / permutation seed (default 0)"
    )
    p.add_argument(
        "--clip",
        action="store_true",
        help="render C1 | C4 of the representative episode into clip.gif for the report "
        "(MuJoCo off-screen: MUJOCO_GL=egl by default, or osmesa)",
    )
    p.add_argument(
        "--k",
        metavar="K",
        type=int,
        default=5,
        help="kappa validity: steps kappa must stay >= tau_low to count as a detection (default 5)",
    )
    return p


def add_clip(out: Path) -> None:
    """Render the representative episode's C1 | C4 clip into ``out/clip.gif`` and rebuild the
    report; without a renderer, ``clip_note.txt`` says why in one line (the report shows it)."""
    import json
    import os

    os.environ.setdefault("MUJOCO_GL", "egl")  # read when mujoco is first imported
    from epistrap.analysis.report_html import (
        CLIP_FILE,
        CLIP_NOTE_FILE,
        REPRESENTATIVE_FILE,
        write_report,
    )
    from epistrap.utils import atomic_write_bytes, atomic_write_text

    picks = json.loads((out / REPRESENTATIVE_FILE).read_text())
    if not picks:
        note = "no clip: no traced episode in this sweep"
    else:
        agent, pick = next(iter(picks.items()))
        try:
            from epistrap.clip import render_clip

            gif = render_clip(pick["job"], pick["episode"])
            atomic_write_bytes(out / CLIP_FILE, gif)
            (out / CLIP_NOTE_FILE).unlink(missing_ok=True)
            note = None
            print(f"  clip:    {out / CLIP_FILE} ({agent}, {pick['configuration_id']}, "
                  f"episode {pick['episode']})")  # fmt: skip
        except Exception as e:  # no GL context, no display: the report says so, whole otherwise
            first = (str(e).strip().splitlines() or [type(e).__name__])[0]
            note = f"no clip: rendering failed (MUJOCO_GL={os.environ['MUJOCO_GL']}): {first}"
    if note is not None:  # a clip of an earlier analysis would not be this one's
        (out / CLIP_FILE).unlink(missing_ok=True)
        atomic_write_text(out / CLIP_NOTE_FILE, note + "\n")
        print(f"  {note}")
    write_report(out)


def _print_failed(failed: list, shown: int = 20) -> None:
    """The first ``shown`` failed / missing jobs, one line each."""
    if not failed:
        return
    print(f"  {len(failed)} failed / missing job(s) (listed in failed_jobs.csv and summary.md):")
    for row in failed[:shown]:
        print(
            f"    {row.get('job')}: {row.get('configuration_id') or '?'}: "
            f"{row.get('status')}: {row.get('reason')}"
        )
    if len(failed) > shown:
        print(f"    ... and {len(failed) - shown} more")


def _raise_if_malformed(failed: list) -> None:
    """A crashed job is an expected sweep outcome (listed, exit 0); a corrupt results file is bad
    input: the rest is analysed and written, and the command still fails in one line."""
    from epistrap.utils import EpistrapError

    malformed = [r for r in failed if "episodes.csv" in (r.get("reason") or "")]
    if malformed:
        first = malformed[0]
        raise EpistrapError(
            f"{len(malformed)} job dir(s) with an unusable episodes.csv, first "
            f"{first.get('job')}: {first.get('reason')} (the other jobs were analysed)"
        )


def _failed_jobs(out: Path) -> list:
    import csv

    try:
        with open(out / "failed_jobs.csv", newline="") as f:
            return list(csv.DictReader(f))
    except OSError:
        return []
