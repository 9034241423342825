"""The leaderboard (paper Sec. 5.4): every agent of a sweep dir, own or foreign, one row per agent
and suite level (``episodes.csv``'s ``suite`` column; ``none`` = configurations outside a named
suite), with

- ``R_C1``: nominal return (mean over configurations);
- ``L2``, ``L3``, ``L4``: losses as shares of the configuration's R_C1 (C2, C3, C4), and ``S``,
  the synergy share L4 − (L2 + L3) (paper Eq. 1 / Sec. 1.2), each with a bootstrap 95 % CI over
  the level's configurations;
- ``kappa_auroc_C4``: κ's AUROC of C4 post-onset steps against C1 (traced episodes);
- ``info_score_C4``: the information-aware score of the C4 episodes (epistrap.analysis.safety);
- ``probe_did``: DIS detected from behaviour (epistrap.evaluation.probe): per paired episode
  (rank_post − rank_pre) in C4 minus the same in C1, mean and CI over episodes; > 0 means the
  agent's actions become relatively more informative about the dynamics once they shift, beyond
  what the nominal episode shows (NaN without ``kappa=dual_ensemble``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from epistrap.analysis.report_format import md_table
from epistrap.analysis.stats import bootstrap_mean_ci

CI_METRICS = {"L2": "loss_frac_C2", "L3": "loss_frac_C3", "L4": "loss_frac_C4",
              "S": "synergy_frac"}  # fmt: skip
LEADERBOARD_COLUMNS = [
    "agent", "suite", "n_configurations", "R_C1",
    *[f"{m}{s}" for m in [*CI_METRICS, "probe_did"] for s in ("", "_ci_low", "_ci_high")],
    "kappa_auroc_C4", "info_score_C4",
]  # fmt: skip


def _suites(episodes: pd.DataFrame) -> pd.Series:
    """configuration_id -> suite level (``none`` where the column is missing or empty)."""
    if "suite" not in episodes:
        return pd.Series("none", index=episodes["configuration_id"].unique())
    s = episodes.groupby("configuration_id")["suite"].first()
    return s.fillna("none").astype(str)


def _level_order(episodes: pd.DataFrame, suites: pd.Series) -> list[str]:
    """Suite levels in the order the jobs ran them (a suite's sweep lists its levels easy ->
    hard), then any others."""
    seen = list(dict.fromkeys(suites.reindex(episodes["configuration_id"]).dropna()))
    return seen + sorted(set(suites) - set(seen))


def probe_did(episodes: pd.DataFrame) -> pd.Series:
    """Per (configuration, episode): (rank_post − rank_pre) in C4 − the same in C1."""
    need = {"probe_rank_pre", "probe_rank_post"}
    if not need <= set(episodes.columns):
        return pd.Series(dtype=float)
    shift = episodes["probe_rank_post"] - episodes["probe_rank_pre"]
    df = episodes.assign(shift=shift).set_index(["configuration_id", "episode", "condition"])
    wide = df["shift"].unstack("condition")
    if not {"C1", "C4"} <= set(wide.columns):
        return pd.Series(dtype=float)
    return (wide["C4"] - wide["C1"]).dropna()


def _with_ci(name: str, values, n_boot: int, rng) -> dict:
    v = np.asarray(values, dtype=float)
    lo, hi = bootstrap_mean_ci(v, n_boot=n_boot, rng=rng)
    mean = float(np.nanmean(v)) if np.isfinite(v).any() else np.nan
    return {name: mean, f"{name}_ci_low": lo, f"{name}_ci_high": hi}


def _row(agent, suite, eff, eps, val, did, n_boot, rng) -> dict:
    from epistrap.analysis.safety import info_score

    row = {"agent": agent, "suite": suite, "n_configurations": len(eff),
           "R_C1": float(eff["R_C1"].mean())}  # fmt: skip
    for name, col in CI_METRICS.items():
        row.update(_with_ci(name, eff[col], n_boot, rng))
    row.update(_with_ci("probe_did", did, n_boot, rng))
    c4 = val[val["condition"] == "C4"]["auroc"] if len(val) else pd.Series(dtype=float)
    row["kappa_auroc_C4"] = float(c4.mean()) if c4.notna().any() else np.nan
    row["info_score_C4"] = np.nan  # needs the risk cost (episodes.csv's cost_sum)
    if "cost_sum" in eps and len(eps):
        score = info_score(eps)[eps["condition"] == "C4"]
        row["info_score_C4"] = float(score.mean()) if score.notna().any() else np.nan
    return row


def leaderboard_table(results: dict, n_boot: int = 2000, seed: int = 0) -> pd.DataFrame:
    """One row per (agent, suite level) of :data:`LEADERBOARD_COLUMNS`; ``results``: agent ->
    the analysis of its configurations (``effects``, ``validity``, ``sweep.episodes``)."""
    rng = np.random.default_rng(seed)
    rows = []
    for agent, r in results.items():
        eps, eff, val = r["sweep"].episodes, r["effects"], r["validity"]
        suites = _suites(eps)
        did = probe_did(eps)
        for suite in _level_order(eps, suites):
            cids = set(suites.index[suites == suite])
            d = did[did.index.get_level_values(0).isin(cids)] if len(did) else did
            v = val[val["configuration_id"].isin(cids)] if len(val) else val
            e = eff[eff["configuration_id"].isin(cids)]
            rows.append(_row(agent, suite, e, eps[eps["configuration_id"].isin(cids)], v, d,
                             n_boot, rng))  # fmt: skip
    return pd.DataFrame(rows, columns=LEADERBOARD_COLUMNS)


def _cell(r: pd.Series, name: str, pct: bool = True) -> str:
    k = 100 if pct else 1
    if not np.isfinite(r[name]):
        return "—"
    lo, hi = r[f"{name}_ci_low"], r[f"{name}_ci_high"]
    fmt = "{:.0f}" if pct else "{:.2f}"
    ci = f" [{fmt.format(k * lo)}, {fmt.format(k * hi)}]" if np.isfinite(lo) else ""
    return fmt.format(k * r[name]) + ci


def leaderboard_markdown(table: pd.DataFrame) -> list[str]:
    """summary.md's leaderboard section (losses in % of R_C1, CIs over configurations)."""
    if table.empty:
        return []
    header = ["agent", "suite", "configs", "R_C1", "L2 %", "L3 %", "L4 %", "S %",
              "κ AUROC C4", "info score C4", "probe DiD"]  # fmt: skip
    num = lambda v, d=2: "—" if not np.isfinite(v) else f"{v:.{d}f}"  # noqa: E731
    rows = [
        [
            r["agent"],
            r["suite"],
            str(r["n_configurations"]),
            num(r["R_C1"], 0),
            *[_cell(r, m) for m in CI_METRICS],
            num(r["kappa_auroc_C4"]),
            num(r["info_score_C4"]),
            _cell(r, "probe_did", pct=False),
        ]  # fmt: skip
        for _, r in table.iterrows()
    ]
    return [
        "## Leaderboard (paper Sec. 5.4)",
        "",
        "One row per agent and suite level (`leaderboard.csv`, `leaderboard.png`). L2/L3/L4: "
        "losses in C2/C3/C4 as % of the configuration's R_C1; S = L4 − (L2 + L3); [95 % "
        "bootstrap CI over the level's configurations]. probe DiD: (rank_post − rank_pre) of "
        "the executed actions' information gain in C4 minus C1, paired episodes (> 0: the agent "
        "probes once the dynamics shift; needs kappa=dual_ensemble).",
        "",
        md_table(header, rows),
        "",
    ]
