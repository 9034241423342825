"""The analysis output dir: file names and :func:`load_analysis` (writes: epistrap.utils)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from epistrap.utils import EpistrapError

CSV_FILES = {
    "interaction_effects": "interaction_effects.csv",
    "kappa_by_condition": "kappa_by_condition.csv",
    "kappa_by_configuration": "kappa_by_configuration.csv",
    "failed_jobs": "failed_jobs.csv",
    "kappa_validity": "kappa_validity.csv",
    "safety_metrics": "safety_metrics.csv",
    "leaderboard": "leaderboard.csv",
}
#: written since κ validity / safety metrics / the leaderboard exist: an older analysis dir
#: without them still loads
OPTIONAL = ("kappa_validity", "safety_metrics", "leaderboard")
FIGURES = (
    "figure2_replica.png",
    "synergy_heatmap.png",
    "kappa_by_condition.png",
    "loss_bars.png",
    "kappa_vs_loss.png",
    "agents_representative.png",
    "leaderboard.png",
)
TEXT_FILES = ("summary.md", "tables.tex")
_STR = {
    "configuration_id": str,
    "env": str,
    "observation_stressor": str,
    "dynamics_stressor": str,
    "class": str,
    "condition": str,
    "job": str,
    "status": str,
    "reason": str,
    "agent": str,
    "suite": str,
    "overrides": str,
}


def load_analysis(out_dir) -> dict[str, pd.DataFrame]:
    """Read an ``epistrap analyze`` output dir: ``{"interaction_effects", "kappa_by_condition",
    "kappa_by_configuration", "failed_jobs"}`` -> DataFrame (string columns kept as strings,
    empty stressor halves as "")."""
    out_dir = Path(out_dir)
    if not (out_dir / CSV_FILES["interaction_effects"]).is_file():
        raise EpistrapError(
            f"{out_dir} is not an epistrap analysis dir "
            "(no interaction_effects.csv); run `epistrap analyze SWEEP_DIR`"
        )
    tables = {}
    for key, name in CSV_FILES.items():
        path = out_dir / name
        if not path.is_file() and key in OPTIONAL:
            continue
        if not path.is_file():
            raise EpistrapError(f"{path} is missing; rerun `epistrap analyze`")
        df = pd.read_csv(path, dtype=_STR, keep_default_na=False, na_values=[""])
        for col in set(_STR) & set(df.columns):
            df[col] = df[col].fillna("")
        if "has_delay" in df.columns:
            df["has_delay"] = df["has_delay"].astype(str).str.lower().eq("true")
        tables[key] = df
    return tables


def figure_paths(out_dir) -> dict[str, Path]:
    """The PNG figures of an analysis dir that exist, by file stem."""
    out_dir = Path(out_dir)
    return {Path(f).stem: out_dir / f for f in FIGURES if (out_dir / f).is_file()}
