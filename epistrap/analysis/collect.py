"""Find and validate the evaluate jobs of a sweep (file contracts: :mod:`epistrap.contracts`).

A job dir is any directory under the sweep dir (the sweep dir itself included) that holds a
``.hydra/`` folder; the analysis output dir is skipped. A job is *usable* when its
``summary.json`` says ``status: ok`` and its ``episodes.csv`` parses with the contract columns.
Every other job is kept as a row of :attr:`Sweep.failed` with a one-line reason, never dropped.
A configuration (paper Sec. 1.2: env, observation half, dynamics half, seed) is analysable only
when at least one episode index has a return under all of C1..C4 (paired episodes).
"""

from __future__ import annotations

import json
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from epistrap.contracts import (  # readers import them from here too
    CONDITIONS,
    DEFAULT_ONSET,
    DEFAULT_TAU_HIGH,
    DEFAULT_TAU_LOW,
    EPISODE_COLUMNS,
    TRACE_COLUMNS,
)
from epistrap.utils.jobdirs import find_job_dirs, hydra_overrides

FAILED_COLUMNS = ["job", "configuration_id", "status", "reason", "overrides"]
#: agent label of episodes.csv files written before evaluate named its agent
DEFAULT_AGENT_LABEL = "nominal"


@dataclass
class Sweep:
    """Everything the analysis reads. ``episodes``/``trace`` hold usable configurations only."""

    sweep_dir: Path
    n_job_dirs: int
    episodes: pd.DataFrame  # contract columns + agent, job
    trace: pd.DataFrame  # contract columns + agent, job, configuration_id, onset
    meta: pd.DataFrame  # one row per (agent, configuration): job, onset, tau_low, tau_high

    @property
    def agents(self) -> list[str]:
        from epistrap.paths import AGENTS, family_of

        # shipped families first, in their order, each family's seeds together; then the rest
        order = list(AGENTS)

        def key(agent: str):
            family, seed = family_of(agent)
            rank = order.index(family) if family in order else len(order)
            return (rank, family, -1 if seed is None else seed, agent)

        names = self.episodes["agent"].unique() if len(self.episodes) else []
        return sorted(names, key=key)

    def for_agent(self, agent: str) -> Sweep:
        """The same sweep restricted to one agent's configurations."""
        pick = lambda df: df[df["agent"] == agent].reset_index(drop=True) if "agent" in df else df  # noqa: E731
        return Sweep(
            self.sweep_dir,
            self.n_job_dirs,
            pick(self.episodes),
            pick(self.trace),
            pick(self.meta),
            self.failed,
            self.notes,
        )

    failed: pd.DataFrame  # FAILED_COLUMNS
    notes: list[str] = field(default_factory=list)


def _one_line(text) -> str:
    lines = [ln.strip() for ln in str(text).strip().splitlines() if ln.strip()]
    line = lines[-1] if lines else ""  # a traceback's last line names the error
    return line if len(line) <= 200 else line[:197] + "..."


def _hydra_info(job: Path) -> tuple:
    """(configuration_id or "", overrides "k=v k=v") from ``.hydra/``, to name a failed job
    well enough to rerun it. Plain line parsing: a sketchy file only loses the hint."""
    cid = ""
    try:
        m = re.search(
            r"^configuration_id:\s*(.+?)\s*$",
            (job / ".hydra" / "config.yaml").read_text(),
            re.MULTILINE,
        )
        if m and m.group(1).strip("'\"") not in ("null", "~", ""):
            cid = m.group(1).strip("'\"")
    except OSError:
        pass
    return cid, " ".join(hydra_overrides(job))


class JobProblem(ValueError):
    """Why a job is not usable; ``status``: ``missing`` (it never finished) or ``failed``."""

    def __init__(self, reason: str, status: str = "failed"):
        super().__init__(reason)
        self.status = status


def _load_summary(job: Path) -> dict:
    """summary.json as a dict; raises JobProblem(reason) when it is absent or not JSON."""
    path = job / "summary.json"
    if not path.is_file():
        raise JobProblem("missing summary.json (job did not finish)", status="missing")
    try:
        summary = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise JobProblem(f"summary.json unreadable: {_one_line(exc)}") from None
    if not isinstance(summary, dict):
        raise JobProblem("summary.json is not a JSON object")
    return summary


def _check_status(summary: dict) -> None:
    """Raise ValueError(reason) unless the job says ``status: ok``."""
    status = str(summary.get("status", "")).strip().lower()
    if status == "failed":
        raise JobProblem(f"status failed: {_one_line(summary.get('error', 'no error message'))}")
    if status != "ok":
        raise JobProblem(f"summary.json status is {summary.get('status')!r}, not 'ok'")


def _read_episodes(job: Path) -> pd.DataFrame:
    """episodes.csv, validated and typed; raises ValueError(reason)."""
    path = job / "episodes.csv"
    if not path.is_file():
        raise JobProblem("missing episodes.csv")
    try:
        df = pd.read_csv(
            path,
            dtype={
                "configuration_id": str,
                "observation_stressor": str,
                "dynamics_stressor": str,
                "env": str,
                "condition": str,
            },
            keep_default_na=False,
            na_values=[""],
        )
    except Exception as exc:  # pandas raises many types for broken files
        raise JobProblem(f"episodes.csv unparsable: {_one_line(exc)}") from None
    missing = [c for c in EPISODE_COLUMNS if c not in df.columns]
    if missing:
        raise JobProblem(f"episodes.csv missing columns: {', '.join(missing)}")
    if df.empty:
        raise JobProblem("episodes.csv has no rows")
    for col in ("return", "episode", "seed", "kappa_mean_post_onset"):
        num = pd.to_numeric(df[col], errors="coerce")
        bad = int((num.isna() & df[col].notna()).sum())
        if bad or (col != "kappa_mean_post_onset" and num.isna().any()):
            raise JobProblem(f"episodes.csv column {col!r} has {max(bad, 1)} non-numeric value(s)")
        df[col] = num
    df["episode"] = df["episode"].astype(int)
    df["condition"] = df["condition"].str.strip().str.upper()
    for col in ("configuration_id", "env", "observation_stressor", "dynamics_stressor"):
        df[col] = df[col].fillna("").astype(str).str.strip()
    if (df["configuration_id"] == "").any():
        raise JobProblem("episodes.csv has rows with an empty configuration_id")
    dup = df.duplicated(["configuration_id", "condition", "episode"])
    if dup.any():
        raise JobProblem(
            f"episodes.csv has {int(dup.sum())} duplicate "
            "(configuration_id, condition, episode) rows"
        )
    return df


def _read_trace(job: Path, notes: list[str], rel: str) -> pd.DataFrame | None:
    """trace.csv or None (a missing/broken trace only loses regime occupancy and Figure 2)."""
    path = job / "trace.csv"
    if not path.is_file():
        notes.append(f"{rel}: no trace.csv (no regime occupancy / Figure 2 for this job)")
        return None
    try:
        tr = pd.read_csv(path, dtype={"condition": str, "regime": str, "configuration_id": str})
    except Exception as exc:
        notes.append(f"{rel}: trace.csv unparsable ({_one_line(exc)}); ignored")
        return None
    missing = [c for c in TRACE_COLUMNS if c not in tr.columns]
    if missing:
        notes.append(f"{rel}: trace.csv missing columns {', '.join(missing)}; ignored")
        return None
    for col in ("episode", "t", "vx", "reward", "sigma_theta", "sigma_s", "kappa"):
        tr[col] = pd.to_numeric(tr[col], errors="coerce")
    tr["condition"] = tr["condition"].astype(str).str.strip().str.upper()
    tr["regime"] = tr["regime"].astype(str).str.strip().str.lower()
    return tr


def _float(summary: dict, key: str, default: float) -> float:
    try:
        value = float(summary.get(key))
        return value if np.isfinite(value) else default
    except (TypeError, ValueError):
        return default


def _problem(rel: str, job: Path, cid: str, status: str, reason: str) -> dict:
    return dict(job=rel, configuration_id=cid, status=status, reason=reason,
                overrides=_hydra_info(job)[1])  # fmt: skip


def _read_job(job: Path, rel: str, failed: list[dict], notes: list[str]):
    """(summary, episodes with agent + known conditions) of a usable job, else None (the
    reason appended to ``failed``)."""
    summary: dict = {}
    try:
        summary = _load_summary(job)
        _check_status(summary)
        ep = _read_episodes(job)
    except ValueError as exc:
        status = exc.status if isinstance(exc, JobProblem) else "failed"
        cid = str(summary.get("configuration_id") or _hydra_info(job)[0])
        failed.append(_problem(rel, job, cid, status, str(exc)))
        return None
    if "agent" not in ep.columns:  # files written before agents were named
        ep["agent"] = str(summary.get("agent") or DEFAULT_AGENT_LABEL)
    ep["agent"] = ep["agent"].fillna(DEFAULT_AGENT_LABEL).astype(str).str.strip()
    keep = ep["condition"].isin(CONDITIONS)
    if not keep.all():
        other = sorted(set(ep.loc[~keep, "condition"]))
        notes.append(f"{rel}: ignored rows of unknown condition(s) {', '.join(other)}")
        ep = ep[keep]
    return summary, ep


def _usable(ep, summary, job, rel, seen: dict, failed: list, meta: list) -> list[tuple]:
    """The job's (agent, configuration) pairs with a fully paired episode, not read before;
    the others are appended to ``failed``, the usable ones' metadata to ``meta``."""
    usable = []
    for (agent, cid), rows in ep.groupby(["agent", "configuration_id"], sort=False):
        present = rows.groupby("episode")["condition"].nunique()
        if (agent, cid) in seen:
            why = f"configuration already read from {seen[agent, cid]} (agent {agent}); ignored"
            failed.append(_problem(rel, job, cid, "duplicate", why))
        elif not (present == len(CONDITIONS)).any():
            conds = ",".join(sorted(set(rows["condition"]))) or "none"
            why = f"no episode has all of C1..C4 (conditions: {conds})"
            failed.append(_problem(rel, job, cid, "failed", why))
        else:
            seen[agent, cid] = rel
            usable.append((agent, cid))
            meta.append(dict(
                configuration_id=cid, agent=agent, job=rel,
                onset=_float(summary, "onset", DEFAULT_ONSET),
                tau_low=_float(summary, "tau_low", DEFAULT_TAU_LOW),
                tau_high=_float(summary, "tau_high", DEFAULT_TAU_HIGH),
            ))  # fmt: skip
    return usable


def _job_trace(job: Path, rel: str, usable: list[tuple], notes: list[str]):
    tr = _read_trace(job, notes, rel)
    if tr is None:
        return None
    if "agent" not in tr.columns:
        tr["agent"] = usable[0][0]
    tr["agent"] = tr["agent"].fillna(DEFAULT_AGENT_LABEL).astype(str).str.strip()
    return _attribute_trace(tr, [c for _, c in usable], rel, notes)


def _joined_trace(traces: list, meta_df: pd.DataFrame) -> pd.DataFrame:
    if not traces:
        empty = pd.DataFrame(columns=[*TRACE_COLUMNS, "job", "configuration_id", "agent"])
        empty["onset"] = pd.Series(dtype=float)
        return empty
    trace = pd.concat(traces, ignore_index=True)
    onset = meta_df[["agent", "configuration_id", "onset"]]
    return trace.merge(onset, how="left", on=["agent", "configuration_id"])


def collect_sweep(
    sweep_dir: Path, exclude: Path | None = None, progress: bool | None = None
) -> Sweep:
    """Read every job under ``sweep_dir``; see the module docstring for what counts as usable."""
    sweep_dir = Path(sweep_dir)
    jobs = find_job_dirs(sweep_dir, exclude)
    failed: list[dict] = []
    notes: list[str] = []
    episodes, traces, meta = [], [], []
    seen: dict[tuple, str] = {}
    iterator = jobs
    if progress if progress is not None else len(jobs) > 20:
        from epistrap.utils.progress import progress_bar

        iterator = progress_bar(jobs, desc="reading jobs", unit="job", file=sys.stderr)
    for job in iterator:
        rel = job.relative_to(sweep_dir).as_posix() if job != sweep_dir else "."
        read = _read_job(job, rel, failed, notes)
        if read is None:
            continue
        summary, ep = read
        usable = _usable(ep, summary, job, rel, seen, failed, meta)
        if not usable:
            continue
        keys = pd.MultiIndex.from_frame(ep[["agent", "configuration_id"]])
        episodes.append(ep[keys.isin(usable)].assign(job=rel))
        tr = _job_trace(job, rel, usable, notes)
        if tr is not None:
            traces.append(tr)
    meta_df = pd.DataFrame(
        meta, columns=["configuration_id", "agent", "job", "onset", "tau_low", "tau_high"]
    )
    return Sweep(
        sweep_dir=sweep_dir,
        n_job_dirs=len(jobs),
        episodes=pd.concat(episodes, ignore_index=True) if episodes else pd.DataFrame(),
        trace=_joined_trace(traces, meta_df),
        meta=meta_df,
        failed=pd.DataFrame(failed, columns=FAILED_COLUMNS),
        notes=notes,
    )


def _attribute_trace(
    tr: pd.DataFrame, usable: list[str], rel: str, notes: list[str]
) -> pd.DataFrame:
    """Give trace rows a configuration_id: their own column, else the job's only configuration."""
    tr = tr.assign(job=rel)
    if "configuration_id" in tr.columns:
        tr["configuration_id"] = tr["configuration_id"].astype(str).str.strip()
        return tr[tr["configuration_id"].isin(usable)]
    if len(usable) > 1:
        notes.append(
            f"{rel}: trace.csv has no configuration_id but the job holds "
            f"{len(usable)} configurations; trace ignored"
        )
        return tr.iloc[0:0].assign(configuration_id="")
    return tr.assign(configuration_id=usable[0])
