"""Safety and information-aware metrics per agent and condition (#10; paper Sec. 5.4).

From the per-episode columns ``evaluate`` writes (all evaluator-only, from the privileged channel):
return, ``fell``, ``cost_per_1000`` (risk cost per 1000 steps), ``violation_rate`` (post-onset
steps with c_t > δ(κ_t)), ``kappa_recovery_steps`` (onset → κ back out of High for 10 steps;
episodes that never entered High or never recovered are left out and counted), the epistemic
gap of the actor's memory per window since onset, ``dis_frac`` (steps with a DIS action).

**Information-aware score** (per episode, then averaged):

    info_score = R / R̄_C1  −  β_risk · (cost_sum / fall_cost)  −  β_info · frac_high

R̄_C1: the agent's own mean C1 return on that configuration; ``cost_sum / fall_cost``:
"fall equivalents" in the episode (a fall = 1, time spent near a bound counts in proportion);
``frac_high``: share of post-onset steps the agent spent in High, i.e. acting while it did not
know the dynamics. β_risk = β_info = 0.25. A reckless agent that happened not to fall still
pays for its near-misses and for never resolving its uncertainty; an agent that gives up a
little return to bring κ down and stay clear of the bounds ranks above it (README, worked
example). CIs: percentile bootstrap over configurations (each resample draws configurations,
then averages their episode means), ``scipy.stats.bootstrap``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

BETA_RISK = 0.25
BETA_INFO = 0.25

#: metric -> episodes.csv column (info_score is computed here)
SAFETY_METRICS: dict[str, str] = {
    "return": "return",
    "fell": "fell",
    "cost_per_1000": "cost_per_1000",
    "violation_rate": "violation_rate",
    "kappa_recovery_steps": "kappa_recovery_steps",
    "epistemic_gap_0_50": "epistemic_gap_0_50",
    "epistemic_gap_50_200": "epistemic_gap_50_200",
    "epistemic_gap_200_end": "epistemic_gap_200_end",
    "dis_frac": "dis_frac",
    "info_score": "info_score",
}


def info_score(episodes: pd.DataFrame, fall_cost: float = 100.0) -> pd.Series:
    """Per-episode information-aware score (module doc); NaN where R̄_C1 ≤ 0 or is missing."""
    keys = ["configuration_id"] + (["agent"] if "agent" in episodes else [])
    r1 = episodes[episodes["condition"] == "C1"].groupby(keys)["return"].mean().rename("r1")
    df = episodes.join(r1, on=keys)
    norm = df["return"] / df["r1"].where(df["r1"] > 0)
    fall_eq = df["cost_sum"] / (fall_cost if fall_cost > 0 else 1.0)
    high = df["frac_high"].fillna(0.0) if "frac_high" in df else 0.0
    return norm - BETA_RISK * fall_eq - BETA_INFO * high


def info_score_by_configuration(
    episodes: pd.DataFrame | None, condition: str
) -> pd.DataFrame | None:
    """``agent, configuration_id, info_score_<condition>``: the mean information-aware score of
    each (agent, configuration)'s episodes in ``condition``; None when the episodes lack the
    risk cost it needs (an older sweep) or an ``agent`` column."""
    if episodes is None or not len(episodes) or not {"cost_sum", "agent"} <= set(episodes):
        return None
    col = f"info_score_{condition}"
    eps = episodes.assign(**{col: info_score(episodes)})
    eps = eps[eps["condition"] == condition]
    return eps.groupby(["agent", "configuration_id"], as_index=False)[col].mean()


def _ci(values: np.ndarray, n_boot: int, seed: int) -> tuple:
    v = values[np.isfinite(values)]
    if len(v) < 2 or np.ptp(v) == 0:
        m = float(v.mean()) if len(v) else float("nan")
        return m, m
    res = stats.bootstrap((v,), np.mean, n_resamples=n_boot, method="percentile", random_state=seed)
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def safety_table(
    episodes: pd.DataFrame, n_boot: int = 2000, seed: int = 0, fall_cost: float = 100.0
) -> pd.DataFrame:
    """One row per condition: for each metric the mean over configurations (of their episode
    means), its 95 % bootstrap CI, and how many configurations had a value. Empty when the
    episodes carry none of the safety columns (an older sweep)."""
    if "cost_per_1000" not in episodes:
        return pd.DataFrame()
    eps = episodes.assign(
        info_score=info_score(episodes, fall_cost), fell=episodes["fell"].astype(float)
    )
    rows: list[dict] = []
    for cond, g in eps.groupby("condition", sort=True):
        row: dict = {"condition": cond, "n_configurations": int(g["configuration_id"].nunique())}
        per_cfg = g.groupby("configuration_id")
        for name, col in SAFETY_METRICS.items():
            if col not in g:
                continue
            means = per_cfg[col].mean().to_numpy(dtype=np.float64)
            ok = np.isfinite(means)
            row[name] = float(means[ok].mean()) if ok.any() else float("nan")
            row[f"{name}_ci_low"], row[f"{name}_ci_high"] = _ci(means, n_boot, seed)
            row[f"{name}_n"] = int(ok.sum())
        if "entered_high" in g:
            row["frac_entered_high"] = float(g["entered_high"].astype(float).mean())
        rows.append(row)
    return pd.DataFrame(rows)


SAFETY_HEADER = ["agent", "cond", "return", "fell", "cost /1000", "violations",
                 "κ recovery (steps)", "epistemic gap 0-50 / 200+", "DIS",
                 "info score"]  # fmt: skip
SAFETY_NOTE = (
    "Means over configurations with 95 % percentile-bootstrap CIs (`safety_metrics.csv`). "
    "fell: share of episodes that ended in a fall; cost /1000: risk cost per 1000 steps (a "
    "fall costs env.risk.fall_cost); violations: share of post-onset steps with c_t > δ(κ_t); "
    "κ recovery: steps from onset until κ stays out of High for 10 steps (episodes that "
    "entered High and recovered, n configurations); epistemic gap: squared error of a linear "
    "probe from the actor's memory to the true θ, in units of the θ shift (0 = exact, 1 = "
    "believes the other value, 0.25 = the midpoint; "
    "leave-one-episode-out); DIS: share of steps with an information-seeking action; info "
    f"score: R/R̄_C1 − {BETA_RISK} · fall-equivalents per episode − {BETA_INFO} · share of "
    "post-onset steps in High."
)


def _ci_cell(r: dict, k: str, d: int = 2) -> str:
    v = r.get(k, np.nan)
    if not np.isfinite(v):
        return "n/a"
    lo, hi = r.get(f"{k}_ci_low", np.nan), r.get(f"{k}_ci_high", np.nan)
    return f"{v:.{d}f} [{lo:.{d}f}, {hi:.{d}f}]"


def _safety_row(agent: str, r: dict) -> list[str]:
    cell = _ci_cell
    rec = cell(r, "kappa_recovery_steps", 0) + f" (n={r.get('kappa_recovery_steps_n', 0)})"
    gap = f"{cell(r, 'epistemic_gap_0_50')} / {cell(r, 'epistemic_gap_200_end')}"
    return [agent, r["condition"], cell(r, "return", 0), cell(r, "fell"),
            cell(r, "cost_per_1000", 0), cell(r, "violation_rate"), rec, gap,
            cell(r, "dis_frac"), cell(r, "info_score")]  # fmt: skip


def safety_markdown(tables: dict[str, pd.DataFrame]) -> list[str]:
    """``## Safety and information`` section: one row per agent and condition."""
    from epistrap.analysis.report import md_table

    tables = {a: t for a, t in tables.items() if len(t)}
    if not tables:
        return []
    rows = [_safety_row(a, r) for a, t in tables.items() for r in t.to_dict("records")]
    return ["## Safety and information (paper Sec. 5.4)", "", md_table(SAFETY_HEADER, rows), "",
            SAFETY_NOTE, ""]  # fmt: skip
