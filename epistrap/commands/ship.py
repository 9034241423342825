"""``epistrap ship RUN_DIR NAME``: a training run becomes a shipped agent
(:func:`epistrap.ship.ship`)."""

from __future__ import annotations

import textwrap


def parser():
    import argparse

    p = argparse.ArgumentParser(
        prog="epistrap ship",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=textwrap.dedent(
            """\
            Ship a training run as a reference agent: checkpoint, .hydra/config.yaml and
            overrides.yaml, train_log.csv and train_episodes.csv.gz cut at the checkpoint's
            frames, summary.json (run_frames, selected_checkpoint_frames, ...) and the App. B
            calibration (regime/calibrated.yaml, calibration.csv/.json) into
            epistrap/assets/<folder>/ (<folder>_s<SEED> for another training seed of the
            family). Built in a temp dir beside it and renamed into place only when every step
            succeeded; an existing folder is replaced only then.

            --select (benchmarks/results/robust_single_select/RULE.md): score every saved
            checkpoint (RUN_DIR/checkpoints/frames_*.pt, written with
            agent.keep_checkpoints=true, and RUN_DIR/checkpoint.pt) on +stressor=combined with
            validation episode seeds, C1-C3 only (C4 is never run); among those with
            R_C1 >= --min-r-c1 ship the highest min(R_C2, R_C3) (a tie: fewer frames). The
            table goes to DEST/selection.csv. Without --select: RUN_DIR/checkpoint.pt.

            NAME: a family of epistrap/paths.py's AGENTS (an unknown one lists them), or
            NAME@SEED for another training seed of it."""
        ),
        epilog="example: epistrap ship /work/runs/robust_single robust_single --select",
    )
    _add_arguments(p)
    return p


def _add_arguments(p) -> None:
    """RUN_DIR, NAME and the options (a table: flag, argparse keywords)."""
    p.add_argument("run_dir", metavar="RUN_DIR", help="an `epistrap train` run dir")
    p.add_argument("name", metavar="NAME", help="shipped agent name, or NAME@SEED")
    options = [
        ("--select", dict(action="store_true",
                          help="ship the rule's pick among the run's checkpoints")),
        ("--candidates", dict(metavar="PATH", nargs="+", default=None,
                              help="score these checkpoints instead of the run's "
                              "(implies --select)")),
        ("--checkpoint", dict(metavar="PATH", default=None,
                              help="ship this checkpoint, unscored, instead of "
                              "RUN_DIR/checkpoint.pt")),
        ("--selected", dict(metavar="DIR", default=None,
                            help="ship the checkpoint a study's select stage chose "
                            "(DIR/selected.json), with its selection.csv and rule")),
        ("--seed-of-family", dict(metavar="S", type=int, default=None,
                                  help="the run is training seed S of the family "
                                  "(same as NAME@S)")),
        ("--validation-seed", dict(metavar="S", type=int, default=1000,
                                   help="episode seeds of the score "
                                   "(default 1000; reported tables use 0)")),
        ("--episodes", dict(metavar="N", type=int, default=10,
                            help="episodes per condition (10)")),
        ("--min-r-c1", dict(metavar="R", type=float, default=3000.0,
                            help="validation R_C1 a candidate needs (default 3000)")),
        ("--dry-run", dict(action="store_true", help="score and print the table; write nothing")),
        ("--max-episode-steps", dict(metavar="N", type=int, default=None,
                                     help="env.max_episode_steps of scoring and "
                                     "calibration (smoke tests only)")),
        ("--override", dict(metavar="KEY=VALUE", action="append", default=[],
                            help="a Hydra override appended to the scoring and "
                            "calibration configs, repeatable (smoke tests only; recorded "
                            "in summary.json as ship_overrides)")),
        ("--average-last", dict(metavar="K", type=int, default=0,
                                help="ship the weight average of the run's last K kept "
                                "checkpoints (with --select: score it beside them)")),
        ("--no-progress", dict(action="store_true", help="no progress bar")),
    ]  # fmt: skip
    for flag, kw in options:
        p.add_argument(flag, **kw)


def main(argv):
    args = parser().parse_args(argv)

    from epistrap.ship import ship
    from epistrap.utils import EpistrapError

    if args.validation_seed < 0:
        raise EpistrapError(f"--validation-seed {args.validation_seed}: must be >= 0")
    if args.episodes < 1:
        raise EpistrapError(f"--episodes {args.episodes}: must be >= 1")
    if args.max_episode_steps is not None and args.max_episode_steps < 1:
        raise EpistrapError(f"--max-episode-steps {args.max_episode_steps}: must be >= 1")
    overrides = list(args.override)
    if args.max_episode_steps is not None:
        overrides.insert(0, f"env.max_episode_steps={args.max_episode_steps}")
    res = ship(
        args.run_dir,
        args.name,
        select=args.select,
        candidates=args.candidates,
        checkpoint=args.checkpoint,
        selected=args.selected,
        seed_of_family=args.seed_of_family,
        validation_seed=args.validation_seed,
        episodes=args.episodes,
        min_r_c1=args.min_r_c1,
        dry_run=args.dry_run,
        overrides=overrides,
        progress=not args.no_progress,
        average_last=args.average_last,
    )
    if res.shipped:
        cal = res.calibration
        print(
            f"epistrap ship: {res.checkpoint} (frames {res.frames}) as {res.agent} -> {res.dest}"
            f"  (tau_low {cal.get('tau_low', float('nan')):.3g}, "
            f"tau_high {cal.get('tau_high', float('nan')):.3g}; "
            f"checkpoint={res.agent})"
        )
