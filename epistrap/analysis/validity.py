"""Does κ measure what it claims? Validity metrics of a sweep's κ traces (``kappa_validity.csv``).

Per configuration and stressed condition Ck (k = 2, 3, 4), against C1 of the same configuration,
from the post-onset steps of the traced episodes (``trace.csv``):

- ``auroc``: P(κ at a random post-onset Ck step > κ at a random post-onset C1 step), ties half
  (the Mann–Whitney U statistic / n_k n_1);
- ``median_delay``: over traced Ck episodes, the first step s ≥ onset from which κ stays ≥ τ_low
  (regime above Low) for ``k`` consecutive steps, as s − onset; ``detection_rate``: the share of
  traced episodes where that happens at all;
- C1 false alarms: ``c1_frac_above_low`` / ``c1_frac_above_high`` (share of post-onset C1 steps
  with κ ≥ τ_low / > τ_high) and ``c1_alarms_per_1000`` (rising edges into ≥ τ_low per 1000 steps).

Change-point baseline (issue #11): a one-sided CUSUM on the same residual stream, the
unclipped z-score ``z_theta = (MSE_t − μ0)/σ0`` in ``trace.csv`` (:func:`cusum`: g_t =
max(0, g_{t−1} + z_t − drift), an alarm when g_t > threshold, then g restarts at 0; fed from
t = 0 like κ). Columns ``cusum_auroc`` (post-onset g_t of Ck vs C1), ``cusum_median_delay``,
``cusum_detection_rate`` (first alarm at or after onset) and ``c1_cusum_alarms_per_1000``,
``c1_cusum_frac_alarm`` (share of post-onset C1 steps with g_t above the threshold), when the
trace has ``z_theta``.

Sweep level (:func:`harm_correlation`): Spearman ρ between configuration-level mean post-onset κ
and the agent's loss fraction, across configurations and stressed conditions.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

VALIDITY_COLUMNS = [
    "configuration_id",
    "condition",
    "n_steps",
    "n_c1_steps",
    "auroc",
    "median_delay",
    "detection_rate",
    "n_episodes",
    "c1_frac_above_low",
    "c1_frac_above_high",
    "c1_alarms_per_1000",
    "tau_low",
    "tau_high",
    "k",
]
CUSUM_COLUMNS = [
    "cusum_auroc",
    "cusum_median_delay",
    "cusum_detection_rate",
    "c1_cusum_alarms_per_1000",
    "c1_cusum_frac_alarm",
]
#: CUSUM defaults: detect a mean shift of ≈ 1 σ0 (drift = half of it) with a threshold of 5
CUSUM_DRIFT, CUSUM_THRESHOLD = 0.5, 5.0


def cusum(z, drift: float = CUSUM_DRIFT, threshold: float = CUSUM_THRESHOLD):
    """One-sided upper CUSUM of the stream ``z`` (NaN = no observation, g unchanged): returns
    (g [T] — the statistic after each step, alarm [T] bool — steps where g crossed the threshold;
    g restarts at 0 after each alarm)."""
    z = np.asarray(z, float)
    g, alarm = np.zeros(len(z)), np.zeros(len(z), dtype=bool)
    cur = 0.0
    for i, v in enumerate(z):
        if np.isfinite(v):
            cur = max(0.0, cur + v - drift)
        g[i] = cur
        if cur > threshold:
            alarm[i], cur = True, 0.0
    return g, alarm


def _cusum_episode(ep: pd.DataFrame, onset: float, drift: float, threshold: float):
    ep = ep.sort_values("t")
    g, alarm = cusum(ep["z_theta"].to_numpy(), drift, threshold)
    t = ep["t"].to_numpy()
    post = t >= onset
    hits = np.flatnonzero(alarm & post)
    return g[post], alarm[post], (float(t[hits[0]] - onset) if hits.size else np.nan)


def auroc(pos, neg) -> float:
    """Area under the ROC curve of scores ``pos`` (positives) vs ``neg``; NaN if either is empty."""
    pos, neg = np.asarray(pos, float), np.asarray(neg, float)
    pos, neg = pos[np.isfinite(pos)], neg[np.isfinite(neg)]
    if not pos.size or not neg.size:
        return float("nan")
    from scipy.stats import mannwhitneyu

    return float(mannwhitneyu(pos, neg, alternative="two-sided").statistic / (pos.size * neg.size))


def detection_delay(kappa, t, onset: float, tau_low: float, k: int = 5) -> float:
    """Steps from onset to the first post-onset step that starts a run of ``k`` steps with
    κ ≥ τ_low (the run may not leave the episode); NaN when there is none."""
    kappa, t = np.asarray(kappa, float), np.asarray(t, float)
    order = np.argsort(t)
    kappa, t = kappa[order], t[order]
    post = t >= onset
    above = (kappa >= tau_low) & post
    run = 0
    for i in range(len(above)):
        run = run + 1 if above[i] else 0
        if run >= k:
            return float(t[i - k + 1] - onset)
    return float("nan")


def false_alarms(kappa, tau_low: float, tau_high: float) -> dict[str, float]:
    """C1 post-onset κ of one episode (an array) or several (a list of arrays): share of steps
    ≥ τ_low / > τ_high, and rising edges into ≥ τ_low per 1000 steps, counted per episode (an
    episode's first step counts when it is already above). NaN steps count as not above."""
    episodes = (
        [np.asarray(e, float) for e in kappa]
        if isinstance(kappa, list)
        else [np.asarray(kappa, float)]
    )
    n = sum(int(np.isfinite(e).sum()) for e in episodes)
    if not n:
        return {
            "c1_frac_above_low": np.nan,
            "c1_frac_above_high": np.nan,
            "c1_alarms_per_1000": np.nan,
        }
    low = high = edges = 0
    for e in episodes:
        ok = np.isfinite(e)
        above = ok & (np.nan_to_num(e) >= tau_low)
        low += int(above.sum())
        high += int((ok & (np.nan_to_num(e) > tau_high)).sum())
        edges += int(above[:1].sum()) + int(np.sum(above[1:] & ~above[:-1]))
    return {
        "c1_frac_above_low": low / n,
        "c1_frac_above_high": high / n,
        "c1_alarms_per_1000": 1000.0 * edges / n,
    }


def _c1_cusum(tr: pd.DataFrame, onset: float, drift: float, threshold: float):
    """(C1's CUSUM statistics over its post-onset steps, its false-alarm columns)."""
    c1_cs = [
        _cusum_episode(g, onset, drift, threshold)
        for _, g in tr[tr["condition"] == "C1"].groupby("episode")
    ]
    c1_g = np.concatenate([c[0] for c in c1_cs]) if c1_cs else np.array([])
    n_c1 = sum(len(c[0]) for c in c1_cs)
    alarms = sum(int(c[1].sum()) for c in c1_cs)
    return c1_g, {
        "c1_cusum_alarms_per_1000": 1000.0 * alarms / n_c1 if n_c1 else np.nan,
        "c1_cusum_frac_alarm": float((c1_g > threshold).mean()) if n_c1 else np.nan,
    }


def _cusum_columns(ck, onset, drift, threshold, c1_g, c1_fa) -> dict:
    """The CUSUM baseline's columns of one stressed condition."""
    cs = [_cusum_episode(g, onset, drift, threshold) for _, g in ck.groupby("episode")]
    cd = [c[2] for c in cs]
    return dict(
        cusum_auroc=auroc(np.concatenate([c[0] for c in cs]) if cs else [], c1_g),
        cusum_median_delay=float(np.nanmedian(cd)) if np.isfinite(cd).any() else np.nan,
        cusum_detection_rate=float(np.mean(np.isfinite(cd))) if cd else np.nan,
        **c1_fa,
    )


def _configuration_rows(cid, tr, m, k: int, drift: float, threshold: float) -> list[dict]:
    """The C2..C4 rows of one configuration's trace."""
    onset, lo, hi = float(m["onset"]), float(m["tau_low"]), float(m["tau_high"])
    post = tr[tr["t"] >= onset]
    c1 = post[post["condition"] == "C1"].sort_values(["episode", "t"])
    fa = false_alarms([g["kappa"].to_numpy() for _, g in c1.groupby("episode")], lo, hi)
    has_z = "z_theta" in tr.columns and tr["z_theta"].notna().any()
    if has_z:
        c1_g, c1_fa = _c1_cusum(tr, onset, drift, threshold)
    rows = []
    for cond in ("C2", "C3", "C4"):
        ck = tr[tr["condition"] == cond]
        delays = [
            detection_delay(g["kappa"], g["t"], onset, lo, k) for _, g in ck.groupby("episode")
        ]
        row = dict(
            configuration_id=cid,
            condition=cond,
            n_steps=int((ck["t"] >= onset).sum()),
            n_c1_steps=len(c1),
            auroc=auroc(ck.loc[ck["t"] >= onset, "kappa"], c1["kappa"]),
            median_delay=float(np.nanmedian(delays)) if np.isfinite(delays).any() else np.nan,
            detection_rate=float(np.mean(np.isfinite(delays))) if delays else np.nan,
            n_episodes=len(delays),
            **fa,
            tau_low=lo,
            tau_high=hi,
            k=int(k),
        )
        if has_z:
            row.update(_cusum_columns(ck, onset, drift, threshold, c1_g, c1_fa))
        rows.append(row)
    return rows


def kappa_validity(
    trace: pd.DataFrame,
    meta: pd.DataFrame,
    k: int = 5,
    drift: float = CUSUM_DRIFT,
    threshold: float = CUSUM_THRESHOLD,
) -> pd.DataFrame:
    """One row per (configuration, C2..C4) of :data:`VALIDITY_COLUMNS` (+ :data:`CUSUM_COLUMNS`
    when the trace has ``z_theta``; see module docstring)."""
    rows = []
    if trace is None or trace.empty:
        return pd.DataFrame(columns=VALIDITY_COLUMNS)
    info = meta.set_index("configuration_id")
    for cid, tr in trace.groupby("configuration_id", sort=True):
        if cid not in info.index:
            continue
        m = info.loc[cid]
        m = m.iloc[0] if isinstance(m, pd.DataFrame) else m
        rows += _configuration_rows(cid, tr, m, k, drift, threshold)
    cols = VALIDITY_COLUMNS + (CUSUM_COLUMNS if any("cusum_auroc" in r for r in rows) else [])
    return pd.DataFrame(rows, columns=cols)


def harm_correlation(effects: pd.DataFrame, by_configuration: pd.DataFrame) -> dict[str, float]:
    """Spearman ρ (and p) of configuration-level mean post-onset κ vs the loss fraction, over
    every (configuration, C2..C4) pair with both numbers."""
    from scipy.stats import spearmanr

    loss = effects.melt(
        id_vars=["configuration_id"],
        value_vars=["loss_frac_C2", "loss_frac_C3", "loss_frac_C4"],
        var_name="condition",
        value_name="loss_frac",
    )
    loss["condition"] = loss["condition"].str[-2:]
    kap = by_configuration[["configuration_id", "condition", "kappa_mean"]]
    both = loss.merge(kap, on=["configuration_id", "condition"]).dropna(
        subset=["loss_frac", "kappa_mean"]
    )
    if len(both) < 3 or both["kappa_mean"].nunique() < 2 or both["loss_frac"].nunique() < 2:
        return {"spearman_rho": float("nan"), "spearman_p": float("nan"), "n": int(len(both))}
    res = spearmanr(both["kappa_mean"], both["loss_frac"])
    return {
        "spearman_rho": float(res.statistic),
        "spearman_p": float(res.pvalue),
        "n": int(len(both)),
    }


def validity_summary(validity: pd.DataFrame, harm: dict | None) -> pd.DataFrame:
    """Sweep-level rows per condition: median AUROC, median delay, detection rate, C1 alarms."""
    if validity.empty:
        return pd.DataFrame()
    g = validity.groupby("condition")
    out = pd.DataFrame(
        {
            "configurations": g.size(),
            "auroc_median": g["auroc"].median(),
            "auroc_min": g["auroc"].min(),
            "median_delay": g["median_delay"].median(),
            "detection_rate": g["detection_rate"].mean(),
        }
    ).reset_index()
    c1 = validity.drop_duplicates("configuration_id")
    out["c1_frac_above_low"] = float(c1["c1_frac_above_low"].mean())
    out["c1_frac_above_high"] = float(c1["c1_frac_above_high"].mean())
    out["c1_alarms_per_1000"] = float(c1["c1_alarms_per_1000"].mean())
    if "cusum_auroc" in validity.columns:
        out["cusum_auroc_median"] = g["cusum_auroc"].median().to_numpy()
        out["cusum_median_delay"] = g["cusum_median_delay"].median().to_numpy()
        out["cusum_detection_rate"] = g["cusum_detection_rate"].mean().to_numpy()
        out["c1_cusum_alarms_per_1000"] = float(c1["c1_cusum_alarms_per_1000"].mean())
    if harm:
        out["harm_spearman_rho"] = harm["spearman_rho"]
    return out
