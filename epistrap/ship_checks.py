"""`epistrap ship`'s inputs: the run dir and the target name and seed checked, the candidate
checkpoints found (and ``--average-last``'s average written beside them); re-exported by
:mod:`epistrap.ship`."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from epistrap import paths
from epistrap.utils import EpistrapError

RUN_FILES = ("summary.json", "train_log.csv", ".hydra/config.yaml", ".hydra/overrides.yaml")


def find_candidates(run_dir: Path) -> list[Path]:
    """``RUN_DIR/checkpoints/frames_*.pt`` (``agent.keep_checkpoints=true``) by name, then
    ``RUN_DIR/checkpoint.pt``: those that exist."""
    run_dir = Path(run_dir)
    found = sorted((run_dir / "checkpoints").glob("frames_*.pt"))
    last = run_dir / "checkpoint.pt"
    return [*found, last] if last.is_file() else found


def distinct_files(checkpoints: list[Path]) -> list[Path]:
    """The files once each by content, first occurrence kept: ``checkpoint.pt`` is a copy of
    the last kept ``frames_*.pt`` and would be scored twice."""
    seen: dict[str, Path] = {}
    for p in checkpoints:
        seen.setdefault(paths.file_sha1(p), Path(p))
    return list(seen.values())


def write_average(run_dir: Path, k: int) -> Path:
    """``RUN_DIR/checkpoints/average_last<K>_<frames>.pt``: the weight average of the last ``k``
    kept checkpoints (:func:`epistrap.policy.checkpoint.average_checkpoints`), written
    atomically; one-line errors for k < 2 or fewer kept checkpoints."""
    from epistrap.policy.checkpoint import average_checkpoints, save_checkpoint

    kept = sorted((Path(run_dir) / "checkpoints").glob("frames_*.pt"))
    if k < 2 or len(kept) < k:
        raise EpistrapError(
            f"--average-last {k}: needs 2 <= K <= the run's kept checkpoints ({len(kept)} in "
            f"{Path(run_dir) / 'checkpoints'}; train with agent.keep_checkpoints=true)"
        )
    state = average_checkpoints(kept[-k:])
    path = Path(run_dir) / "checkpoints" / f"average_last{k}_{int(state['frames']):08d}.pt"
    state.pop("format", None)
    return save_checkpoint(path, **state)


def resolve_target(name: str, seed_of_family: int | None = None) -> tuple[str, int | None, str]:
    """``NAME`` / ``NAME@SEED`` (+ ``--seed-of-family``) -> (family, seed or None, agent id as
    written to the ``agent`` column). Unknown names are a one-line error listing the valid ones."""
    family, seed = paths.split_agent(name)
    if family not in paths.AGENTS:
        raise EpistrapError(
            f"unknown agent name {name!r} (valid: {', '.join(paths.AGENTS)}; "
            f"NAME{paths.SEED_SEP}SEED or --seed-of-family S for another training seed)"
        )
    if seed_of_family is not None:
        if seed_of_family < 0:
            raise EpistrapError(f"--seed-of-family {seed_of_family}: must be >= 0")
        if seed is not None and seed != seed_of_family:
            raise EpistrapError(
                f"{name} and --seed-of-family {seed_of_family} name two different seeds"
            )
        seed = seed_of_family
    return family, seed, paths.agent_id(family, seed)


def check_run_dir(run_dir: Path) -> None:
    if not run_dir.is_dir():
        raise EpistrapError(f"run dir {str(run_dir)!r} does not exist")
    missing = [f for f in RUN_FILES if not (run_dir / f).is_file()]
    if missing:
        raise EpistrapError(
            f"run dir {str(run_dir)!r} lacks {', '.join(missing)} "
            "(not an `epistrap train` run dir?)"
        )
    try:
        summary = json.loads((run_dir / "summary.json").read_text())
        columns = set(pd.read_csv(run_dir / "train_log.csv", nrows=0).columns)
    except (OSError, ValueError) as e:
        raise EpistrapError(
            f"run dir {str(run_dir)!r}: unreadable summary.json or train_log.csv "
            f"({type(e).__name__})"
        ) from None
    if not isinstance(summary, dict) or "frames" not in columns:
        raise EpistrapError(
            f"run dir {str(run_dir)!r}: summary.json is not an object or train_log.csv has no "
            "frames column"
        )


def check_seed(family: str, seed: int | None, name: str, trained_seed) -> None:
    """The run's training seed must be the one it is shipped as: ``NAME@S`` is seed S; a plain
    ``NAME`` is the family's default seed (its folder's summary.json ``seed``) when shipped."""
    if not isinstance(trained_seed, int):
        return
    if seed is not None and trained_seed != seed:
        raise EpistrapError(
            f"the checkpoint was trained with seed {trained_seed}, not {seed}: ship it as "
            f"{family}{paths.SEED_SEP}{trained_seed}"
        )
    default = paths.default_seed(family)
    if seed is None and default is not None and trained_seed != default:
        raise EpistrapError(
            f"{name}'s shipped default seed is {default}; the checkpoint was trained with seed "
            f"{trained_seed}: ship it as {family}{paths.SEED_SEP}{trained_seed} "
            f"(or --seed-of-family {trained_seed})"
        )


def read_selected(selected: Path, default_bar: float) -> tuple[Path, pd.DataFrame | None, dict]:
    """A study select stage's pick (``DIR/selected.json``, :mod:`epistrap.study.select`): the
    checkpoint, its scored table (``DIR/selection.csv``; None for ``last``) and the selection
    record summary.json keeps (the rule, its R_C1 bar — ``default_bar`` for a selected.json from
    before the recipes' own bar — and where it came from)."""
    path = Path(selected).expanduser() / "selected.json"
    try:
        chosen = json.loads(path.read_text())
        ckpt = Path(chosen["checkpoint"])
    except FileNotFoundError:
        raise EpistrapError(f"--selected {selected}: no selected.json there") from None
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise EpistrapError(f"--selected {selected}: unreadable selected.json ({e})") from None
    csv = path.parent / "selection.csv"
    table = pd.read_csv(csv) if csv.is_file() else None
    bar = None if chosen.get("rule") == "last" else chosen.get("min_r_c1", default_bar)
    record = {"rule": chosen.get("rule"), "min_r_c1": bar,
              "selected": str(path.parent.resolve()),
              "candidates": None if table is None else len(table)}  # fmt: skip
    return ckpt, table, record


def candidate_pool(run_dir: Path, select: bool, candidates, checkpoint) -> list[Path]:
    """The checkpoints to consider, existing files only (one-line errors otherwise)."""
    if checkpoint is not None and (select or candidates):
        raise EpistrapError(
            "--checkpoint ships one file; it does not go with --select/--candidates"
        )
    if candidates:
        pool = [Path(p).expanduser() for p in candidates]
    elif checkpoint is not None:
        pool = [Path(checkpoint).expanduser()]
    elif select:
        pool = find_candidates(run_dir)
    else:
        pool = [run_dir / "checkpoint.pt"]
    if not pool:
        raise EpistrapError(
            f"no checkpoint in {str(run_dir)!r} (neither checkpoint.pt nor checkpoints/frames_*.pt)"
        )
    missing = [str(p) for p in pool if not p.is_file()]
    if missing and pool == [run_dir / "checkpoint.pt"]:
        raise EpistrapError(
            f"no checkpoint in {str(run_dir)!r}: no checkpoint.pt (--select scores "
            "checkpoints/frames_*.pt)"
        )
    if missing:
        raise EpistrapError(f"no such checkpoint: {missing[0]}")
    return pool
