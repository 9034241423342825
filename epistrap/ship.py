"""`epistrap ship`: a training run becomes a shipped reference agent (issue #24).

Selection (``benchmarks/results/robust_single_select/RULE.md``). A PPO run's greedy policy swings
from checkpoint to checkpoint, so its last checkpoint is a draw. :func:`score_checkpoint` scores
one checkpoint on the representative configuration (``+stressor=combined``) with *validation*
episode seeds (``seed=1000``; every reported table uses seed 0), under C1-C3 only: the score is
the worse single-half return, min(R_C2, R_C3). :func:`choose` keeps the candidates with
validation R_C1 >= ``min_r_c1`` (3000) and picks the highest score; a tie goes to the candidate
with fewer frames (the earlier checkpoint), then to the one listed first. C4, the compound
outcome the thesis is about, is never run.

Shipping (:func:`ship`). Into ``epistrap/assets/<folder>/`` (:func:`epistrap.paths.agent_dir`:
``<folder>`` = ``AGENTS[NAME]`` for a family's default seed, ``<folder>_s<SEED>`` for another
training seed): the checkpoint as ``checkpoint.pt``, the run's ``.hydra/config.yaml`` and
``overrides.yaml``, ``train_log.csv`` and ``train_episodes.csv.gz`` cut at the checkpoint's
frames, ``summary.json`` (the run's, with ``run_frames``, ``frames``,
``selected_checkpoint_frames``, ``final_return_mean_last10`` of the kept log and ``checkpoint``),
``selection.csv`` (when candidates were scored: one row per candidate with ``eligible`` and
``chosen``) and the App. B calibration (``regime/calibrated.yaml``, ``calibration.csv``,
``calibration.json``; :func:`epistrap.calibrate.calibrate`, what ``epistrap calibrate
checkpoint=NAME progress=false`` computes). Everything is built in a hidden temp dir beside the
destination and renamed into place only when every step succeeded: an existing destination is
moved aside, the new one renamed in, then the old one removed; a failure or interrupt at any
step removes the temp dir and leaves the old destination untouched.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from epistrap import paths
from epistrap.ship_checks import (  # noqa: F401  (re-exported)
    RUN_FILES,
    candidate_pool,
    check_run_dir,
    check_seed,
    distinct_files,
    find_candidates,
    read_selected,
    resolve_target,
    write_average,
)
from epistrap.utils import EpistrapError, atomic_write_csv

CONDITIONS = ("C1", "C2", "C3")
#: the committed rule's defaults (RULE.md)
VALIDATION_SEED, EPISODES, MIN_R_C1 = 1000, 10, 3000.0
#: files a run dir must hold to be shipped (train_episodes.csv is optional)
SCORE_COLUMNS = [
    "checkpoint", "frames", "R_C1", "R_C2", "R_C3", "loss_C2", "loss_C3",
    "fell_C1", "fell_C2", "fell_C3", "score",
]  # fmt: skip


# ------------------------------------------------------------------------------ scoring
def _compose(config_name: str, checkpoint: Path | None, overrides: Sequence[str]):
    """A config as the command line composes it; the checkpoint path is set after composing
    (no Hydra quoting of paths with ``~``, spaces or quotes)."""
    from omegaconf import open_dict

    from epistrap.compose import compose_config

    cfg = compose_config(config_name, list(overrides))
    if checkpoint is not None:
        with open_dict(cfg):
            cfg.checkpoint = str(checkpoint)
    return cfg


def score_overrides(seed: int, episodes: int, overrides: Sequence[str] = ()) -> list[str]:
    """The evaluate overrides of the validation score (``overrides`` last: tests shorten it)."""
    return [
        "+stressor=combined",
        "conditions=[C1,C2,C3]",
        "kappa=none",
        f"seed={seed}",
        f"episodes={episodes}",
        "trace_episodes=0",
        "progress=false",
        *overrides,
    ]


def score_checkpoint(
    path: Path,
    seed: int = VALIDATION_SEED,
    episodes: int = EPISODES,
    overrides: Sequence[str] = (),
) -> dict:
    """One checkpoint's validation row: frames, R_C1..R_C3, losses vs C1, fall rates, score."""
    from epistrap.evaluate import evaluate_frames
    from epistrap.policy.checkpoint import load_checkpoint

    cfg = _compose("evaluate", Path(path), score_overrides(seed, episodes, overrides))
    with tempfile.TemporaryDirectory(prefix="epistrap-score-") as d:
        _, eps, _ = evaluate_frames(cfg, Path(d))
    ret = eps.groupby("condition")["return"].mean()
    fell = eps.groupby("condition")["fell"].mean()
    return {
        "checkpoint": str(path),
        "frames": int(load_checkpoint(path)["frames"]),
        **{f"R_{c}": float(ret[c]) for c in CONDITIONS},
        "loss_C2": float(1 - ret["C2"] / ret["C1"]),
        "loss_C3": float(1 - ret["C3"] / ret["C1"]),
        **{f"fell_{c}": float(fell[c]) for c in CONDITIONS},
        "score": float(min(ret["C2"], ret["C3"])),
    }


def score_candidates(
    checkpoints: Sequence[Path],
    seed: int = VALIDATION_SEED,
    episodes: int = EPISODES,
    overrides: Sequence[str] = (),
    progress: bool = True,
) -> pd.DataFrame:
    """:func:`score_checkpoint` of each (a tqdm bar over them), one row each, by frames."""
    from epistrap.utils.progress import progress_bar

    rows = [
        score_checkpoint(p, seed, episodes, overrides)
        for p in progress_bar(
            list(checkpoints), desc="checkpoints", unit="ckpt", disable=not progress
        )
    ]
    return pd.DataFrame(rows, columns=SCORE_COLUMNS).sort_values("frames", kind="stable")


def choose(table: pd.DataFrame, min_r_c1: float = MIN_R_C1) -> tuple[pd.DataFrame, pd.Series]:
    """The rule: among rows with R_C1 >= ``min_r_c1``, the highest score = min(R_C2, R_C3); a
    tie goes to fewer frames, then to the earlier row. Returns the table with ``eligible`` and
    ``chosen`` columns and the chosen row; no eligible row is a one-line error naming the best
    R_C1 seen."""
    table = table.reset_index(drop=True).copy()
    table["eligible"] = table["R_C1"] >= float(min_r_c1)  # NaN -> False
    table["chosen"] = False
    ok = table[table.eligible]
    if ok.empty:
        if table.empty:
            raise EpistrapError("no candidate checkpoints to choose from")
        best = table.loc[table["R_C1"].idxmax()] if table["R_C1"].notna().any() else table.iloc[0]
        raise EpistrapError(
            f"no candidate reaches validation R_C1 >= {min_r_c1:g} ({len(table)} scored; best "
            f"R_C1 {best.R_C1:.0f} at frames {int(best.frames)}, {Path(best.checkpoint).name})"
        )
    order = ok.assign(_i=ok.index).sort_values(
        ["score", "frames", "_i"], ascending=[False, True, True]
    )
    pick = int(order.index[0])
    table.loc[pick, "chosen"] = True
    return table, table.loc[pick]


# ---------------------------------------------------------------------------- the inputs
def _expected_env(overrides: Sequence[str]):
    """(env config the shipped agent is evaluated on, its observation size)."""
    from epistrap.envs import make_env

    env_cfg = _compose("evaluate", None, score_overrides(VALIDATION_SEED, 1, overrides)).env
    probe = make_env(env_cfg, None)
    obs_dim = int(probe.observation_space.shape[0])
    probe.close()
    return env_cfg, obs_dim


def check_candidates(checkpoints: Sequence[Path], overrides: Sequence[str] = ()) -> dict:
    """Load each (one-line errors for a missing or unreadable file), refuse one trained on
    another env or observation size, drop byte-identical duplicates (``checkpoint.pt`` is a copy
    of the last ``frames_*.pt``). Returns {path: checkpoint dict} in the given order."""
    from epistrap.policy.checkpoint import load_checkpoint

    env_cfg, obs_dim = _expected_env(overrides)
    out = {}
    for p in checkpoints:
        ckpt = load_checkpoint(p)
        cfg = ckpt.get("config") or {}
        trained = (cfg.get("env") or {}).get("gym_id")
        if trained is not None and trained != env_cfg.gym_id:
            raise EpistrapError(
                f"checkpoint {str(p)!r} was trained on {trained}; shipped agents run on "
                f"{env_cfg.gym_id} (env={env_cfg.name})"
            )
        from epistrap.policy.load import input_spec_of

        prev = int(ckpt["obs_dim"]) - input_spec_of(ckpt, p, env_cfg.gym_id).ctx.obs_dim
        if int(ckpt["obs_dim"]) - prev != obs_dim:
            raise EpistrapError(
                f"checkpoint {str(p)!r} has obs dim {int(ckpt['obs_dim']) - prev}; "
                f"{env_cfg.gym_id} has obs dim {obs_dim}"
            )
        out.setdefault(Path(p), ckpt)
    return {p: out[p] for p in distinct_files(list(out))}


# ------------------------------------------------------------------------------ shipping
@dataclass
class ShipResult:
    agent: str
    dest: Path
    checkpoint: Path
    frames: int
    table: pd.DataFrame | None = None
    shipped: bool = False
    calibration: dict = field(default_factory=dict)


def _cut_logs(run_dir: Path, dest: Path, frames: int) -> float | None:
    log = pd.read_csv(run_dir / "train_log.csv")
    atomic_write_csv(log[log.frames <= frames], dest / "train_log.csv")
    eps_path = run_dir / "train_episodes.csv"
    if eps_path.is_file():
        eps = pd.read_csv(eps_path)
        gz = dest / "train_episodes.csv.gz"  # the temp name hides the suffix from pandas
        atomic_write_csv(eps[eps.frames <= frames], gz, compression="gzip")
    if not {"episodes", "episode_return_mean"} <= set(log.columns):
        return None
    kept = log[(log.frames <= frames) & (log.episodes > 0)].tail(10)
    return float(kept.episode_return_mean.mean()) if len(kept) else None


def _summary(run_dir: Path, dest: Path, final: Path, frames: int, last10, extra: dict) -> None:
    summary = json.loads((run_dir / "summary.json").read_text())
    summary.update(
        run_frames=summary.get("frames"),
        frames=frames,
        selected_checkpoint_frames=frames,
        final_return_mean_last10=last10,
        checkpoint=str(final / "checkpoint.pt"),
        **extra,
    )
    (dest / "summary.json").write_text(json.dumps(summary, indent=2))


def calibrate_into(dest: Path, final: Path, overrides: Sequence[str] = ()) -> dict:
    """``epistrap calibrate checkpoint=DEST/checkpoint.pt progress=false`` in-process, its
    outputs moved to DEST (``regime/calibrated.yaml``, ``calibration.csv``/``.json``) and their
    paths made the final folder's. The calibration's rollouts stay in a scratch dir."""
    from epistrap.calibrate import calibrate

    scratch = dest / "calibrate_run"
    cfg = _compose("calibrate", dest / "checkpoint.pt", ["progress=false", *overrides])
    res = calibrate(cfg, scratch)
    (dest / "regime").mkdir(exist_ok=True)
    moves = {
        "regime/calibrated.yaml": "regime/calibrated.yaml",
        "calibration.csv": "calibration.csv",
        "calibration.json": "calibration.json",
    }
    for src, dst in moves.items():
        os.replace(scratch / src, dest / dst)
    shutil.rmtree(scratch)
    yaml = dest / "regime" / "calibrated.yaml"  # its usage comment names the scratch dir
    yaml.write_text(yaml.read_text().replace(str(scratch), str(final)))
    out = {**res["result"], "checkpoint": str(final / "checkpoint.pt")}
    (dest / "calibration.json").write_text(json.dumps(out, indent=2, default=float))
    return out


def _build(tmp: Path, final: Path, run_dir: Path, ckpt: Path, frames: int, table, opts) -> dict:
    shutil.copyfile(ckpt, tmp / "checkpoint.pt")
    (tmp / ".hydra").mkdir()
    for f in ("config.yaml", "overrides.yaml"):
        shutil.copyfile(run_dir / ".hydra" / f, tmp / ".hydra" / f)
    last10 = _cut_logs(run_dir, tmp, frames)
    extra = {"source_checkpoint": str(Path(ckpt).resolve())}
    if table is not None:
        atomic_write_csv(table, tmp / "selection.csv")
    extra["selection"] = opts.get("selection")  # dropped below when there is none
    if opts.get("overrides"):
        extra["ship_overrides"] = list(opts["overrides"])  # a smoke ship, not the real rule
    _summary(run_dir, tmp, final, frames, last10, {k: v for k, v in extra.items() if v})
    return calibrate_into(tmp, final, opts.get("overrides", ()))


def _swap_into_place(tmp: Path, dest: Path) -> None:
    """``tmp`` becomes ``dest``; an existing ``dest`` is moved aside first, put back if the
    second rename fails, and removed only once the new one is in place."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes 0700
    if not dest.exists():
        os.replace(tmp, dest)
        return
    old = Path(tempfile.mkdtemp(prefix=f".{dest.name}.old-", dir=dest.parent))
    os.replace(dest, old)  # onto an empty dir: allowed
    try:
        os.replace(tmp, dest)
    except BaseException:
        os.replace(old, dest)
        raise
    shutil.rmtree(old, ignore_errors=True)


def ship(
    run_dir: str | Path,
    name: str,
    *,
    select: bool = False,
    candidates: Sequence[str | Path] | None = None,
    checkpoint: str | Path | None = None,
    selected: str | Path | None = None,
    seed_of_family: int | None = None,
    validation_seed: int = VALIDATION_SEED,
    episodes: int = EPISODES,
    min_r_c1: float = MIN_R_C1,
    dry_run: bool = False,
    overrides: Sequence[str] = (),
    progress: bool = True,
    echo: Callable[[str], None] = print,
    average_last: int = 0,
) -> ShipResult:
    """Ship ``run_dir`` as agent ``name`` (module docstring). ``select`` or ``candidates``:
    score the candidates and ship the rule's pick; ``checkpoint``: ship that file; ``selected``:
    the pick of a study's select stage in that dir, with its table and rule (unscored here); else
    ``RUN_DIR/checkpoint.pt``; ``average_last`` K: the weight average of the run's last K kept
    checkpoints (:func:`write_average`) is shipped, or with ``select`` scored beside the
    others. ``dry_run``: score and print, write nothing. ``overrides``:
    Hydra overrides appended to the scoring and calibration configs (smoke tests only)."""
    run_dir = Path(run_dir).expanduser()
    family, seed, aid = resolve_target(name, seed_of_family)
    check_run_dir(run_dir)
    table, selection = None, None
    if selected is not None:  # a study chose it: ship that file with its table and record
        if select or candidates or checkpoint is not None or average_last:
            raise EpistrapError("--selected ships a study's pick; it does not go with "
                                "--select/--candidates/--checkpoint/--average-last")  # fmt: skip
        checkpoint, table, selection = read_selected(Path(selected), MIN_R_C1)
    pool = candidate_pool(run_dir, select, candidates, checkpoint)
    if average_last:  # the average joins the candidates (--select) or is what ships
        avg = write_average(run_dir, average_last)
        pool = [*pool, avg] if (select or candidates) else [avg]
    ckpts = check_candidates(pool, overrides)
    for ckpt in ckpts.values():
        check_seed(family, seed, name, (ckpt.get("config") or {}).get("seed"))
    dest = paths.agent_dir(aid)
    pick = next(iter(ckpts))
    if select or candidates or dry_run:
        table = score_candidates(list(ckpts), validation_seed, episodes, overrides, progress)
        if select or candidates:
            table, row = choose(table, min_r_c1)
            pick = Path(row.checkpoint)
        echo(format_table(table))
    frames = int(ckpts[pick]["frames"])
    result = ShipResult(aid, dest, pick, frames, table)
    if dry_run:
        echo(f"dry run: would ship {pick} (frames {frames}) as {aid} -> {dest}")
        return result
    if table is not None and selected is None:
        selection = _selection_record(validation_seed, episodes, min_r_c1, len(ckpts))
    opts = {"overrides": list(overrides), "selection": selection}
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}.ship-", dir=dest.parent))
    try:
        result.calibration = _build(tmp, dest, run_dir, pick, frames, table, opts)
        _swap_into_place(tmp, dest)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    result.shipped = True
    return result


def _selection_record(validation_seed: int, episodes: int, min_r_c1: float, n: int) -> dict:
    """How the shipped checkpoint was chosen (summary.json ``selection``)."""
    return {
        "rule": "max min(R_C2, R_C3) among validation R_C1 >= min_r_c1; tie: fewer frames",
        "validation_seed": validation_seed,
        "episodes": episodes,
        "min_r_c1": min_r_c1,
        "candidates": n,
    }


def format_table(table: pd.DataFrame) -> str:
    show = table.assign(checkpoint=[Path(p).name for p in table.checkpoint])
    return show.round(3).to_string(index=False)
