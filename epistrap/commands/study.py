"""``epistrap study NAME [status] [--dir DIR] [KEY=VALUE ...]`` (:mod:`epistrap.study`)."""

from __future__ import annotations

import shlex
import textwrap
from pathlib import Path


def main(argv):
    args = parser().parse_intermixed_args(argv)
    from epistrap.study import expand, load_study, status_table
    from epistrap.utils import EpistrapError

    action, overrides = "run", list(args.rest)
    if overrides and overrides[0] in ("run", "status"):
        action = overrides.pop(0)
    bad = [o for o in overrides if "=" not in o]
    if bad:
        raise EpistrapError(f"epistrap study: {bad[0]!r} is neither run, status nor KEY=VALUE")
    if args.dir:
        overrides.append(f"dir={args.dir}")
    study = load_study(args.study, overrides)
    root = Path(study.dir)
    _check_dir(root)
    jobs = expand(study, root.resolve())
    if action == "status":
        _print_status(study, root, status_table(jobs))
        return
    from epistrap.study.runner import StudyRunner

    resume = shlex.join(["epistrap", "study", args.study, *args.rest,
                         *(["--dir", args.dir] if args.dir else [])])  # fmt: skip
    print(f"epistrap study {study.name}: {len(jobs)} jobs -> {root}", flush=True)
    from epistrap.study.state import unfinished_run

    for label, path in study.checkpoints.items():
        if why := unfinished_run(path):
            print(f"  warning: checkpoints.{label}={path}: {why}; sweeps evaluate it as it is "
                  "now and are not redone when it changes", flush=True)  # fmt: skip
    code = StudyRunner(study, jobs, resume).run()
    print(f"  status: epistrap study {args.study} status"
          + (f" --dir {args.dir}" if args.dir else ""), flush=True)  # fmt: skip
    if code:
        raise SystemExit(code)


def _check_dir(root: Path) -> None:
    from epistrap.utils import EpistrapError

    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise EpistrapError(f"study dir {root} cannot be created: {e.strerror}") from None
    if not root.is_dir():
        raise EpistrapError(f"study dir {root} is not a directory")


def _print_status(study, root: Path, rows: list[dict]) -> None:
    from epistrap.study.runner import fmt_s

    width = max([len(r["stage"]) + len(r["job"]) + 1 for r in rows] + [3])
    print(f"study {study.name} in {root}")
    print(f"  {'job':<{width}}  {'status':<11} {'time':>8}  reason")
    for r in rows:
        t = fmt_s(r["seconds"]) if r["seconds"] is not None else ""
        print(f"  {r['stage'] + '/' + r['job']:<{width}}  {r['status']:<11} {t:>8}  {r['reason']}")
    counts = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    spent = sum(r["seconds"] or 0 for r in rows)
    print("  " + ", ".join(f"{n} {s}" for s, n in counts.items()) + f"; time spent {fmt_s(spent)}")


def parser():
    import argparse

    p = argparse.ArgumentParser(
        prog="epistrap study",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=textwrap.dedent(
            """\
            Run a declared study (conf/study/NAME.yaml or a path): train each recipe's seeds,
            select their checkpoints, sweep every agent (shipped, trained, foreign) over the
            study's grids and suites, analyse each sweep — as a stage graph whose jobs are keyed
            by their resolved inputs: a rerun skips what is done, redoes what changed or
            failed, and resumes an interrupted training run from its checkpoint.
            `status` prints one table of stages and jobs (done / running / failed with the
            reason / interrupted / stale / pending) and the time spent. KEY=VALUE overrides the
            study file (recipes.0.seeds=[0,1], dir=outputs/mine).
            launcher: local (default) | submitit_local | submitit_slurm (a submitit job per
            training seed, hydra/launcher=submitit_* for the sweeps)."""
        ),
        epilog="example: epistrap study smoke --dir outputs/study_smoke; "
        "epistrap study smoke status --dir outputs/study_smoke",
    )
    p.add_argument("study", metavar="NAME", help="conf/study/NAME.yaml, or a path to a .yaml")
    p.add_argument("--dir", default=None, help="where the study writes (default: its dir key)")
    p.add_argument("rest", nargs="*", metavar="[status] KEY=VALUE",
                   help="'status' for the table; overrides of the study file")  # fmt: skip
    return p
