"""Claims across training seeds (issue #23), with the aggregate statistics of Agarwal et al.
2021, "Deep Reinforcement Learning at the Edge of the Statistical Precipice" (NeurIPS; the
definitions of their ``rliable`` library), in numpy.

Terms. A *family* groups ``agent`` ids by :func:`epistrap.paths.family_of` (``robust_single``
and ``robust_single@1`` are two seeds of ``robust_single``; ``ckpt-1a2b3c4d`` is a family of its
own). A *seed* is one agent id, i.e. one training run. The *tasks* of rliable are our
configurations (``configuration_id``: env, stressor halves and evaluation seed). The input
(``per_agent``) has one row per (agent, configuration) and one column per metric; NaN scores
(e.g. shares of a non-positive R_C1) are left out, and a seed without a finite score does not
count for that metric.

- per-seed value ``v_s``: mean of seed ``s``'s scores over its configurations.
- ``mean``: mean of ``v_s`` over seeds (rliable ``aggregate_mean`` for a complete matrix).
- ``iqm``: interquartile mean of every (seed, configuration) score pooled, rliable
  ``aggregate_iqm`` = ``scipy.stats.trim_mean(scores, 0.25, axis=None)``: sort the n scores,
  drop ``floor(n / 4)`` from each end, average the rest.
- ``sd``: standard deviation (ddof 1) of ``v_s`` across seeds: the seed-to-seed spread.
- CI: 95 % percentile interval of a stratified two-stage bootstrap. Strata are families: each is
  resampled on its own, never mixed with another. Within a family, stage 1 draws as many seeds
  as it has, with replacement; stage 2 draws, within each drawn seed, as many configurations as
  that seed has, with replacement, from that seed's own configurations; mean and IQM are
  recomputed on each resample. NaN below 2 seeds. rliable's ``StratifiedBootstrap`` instead
  takes tasks as strata (runs resampled within each task; ``task_bootstrap=True`` also
  resamples tasks): we keep a seed's configurations together, since a training seed moves all
  of them at once. ``resample_configurations=False`` keeps stage 1 only.
- probability of improvement P(X > Y) (rliable ``probability_of_improvement``): per
  configuration, over every pair (seed x of X, seed y of Y) that has both scores,
  ``[x > y] + 1/2 [x == y]`` averaged (the Mann–Whitney U / (n_x n_y)); then the mean over the
  configurations both families have. Its CI resamples X's seeds and Y's seeds independently
  (configurations stay matched), NaN unless both families have 2 seeds or more.

The bootstrap streams are ``numpy.random.default_rng([seed, crc32(family), crc32(metric)])``:
results do not depend on the order of rows or families.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence

import numpy as np
import pandas as pd

from epistrap.analysis.safety import info_score_by_configuration
from epistrap.paths import AGENTS, family_of

#: per-configuration metric -> (source, label, higher is better, kind:
#: share|return|prob|flag|score);
#: a 0/1 *flag* gets no IQM (trimming a 0/1 sample drops outcomes, not outliers)
METRICS = {
    "R_C1": ("R_C1", "R_C1", True, "return"),
    "R_C4": ("R_C4", "R_C4 (compound)", True, "return"),
    "L2_frac": ("loss_frac_C2", "L2 (PO alone)", False, "share"),
    "L3_frac": ("loss_frac_C3", "L3 (dynamics alone)", False, "share"),
    "L4_frac": ("loss_frac_C4", "L4 (observed)", False, "share"),
    "S_frac": ("synergy_frac", "synergy S / R_C1", False, "share"),
    "meaningful": ("class", "meaningful (S > 5 % of R_C1)", False, "flag"),
    "kappa_auroc_C4": ("auroc", "κ AUROC C4 vs C1", True, "prob"),
    "kappa_detection_C4": ("detection_rate", "κ detection rate C4", True, "share"),
    "info_score_C4": ("info_score", "information-aware score C4", True, "score"),
}
CONFIDENCE = 0.95


def iqm(x: Sequence[float]) -> float:
    """Interquartile mean of the finite values (Agarwal et al. 2021; rliable ``aggregate_iqm``):
    NaN when there are none."""
    x = np.asarray(x, dtype=float).ravel()
    return float(_trimmed_rows(x[np.isfinite(x)][None, :])[0])


def _trimmed_rows(values: np.ndarray) -> np.ndarray:
    """Row-wise 25 % trimmed mean of a 2-D array; NaN entries are absent (ragged rows)."""
    srt = np.sort(values, axis=1)  # NaN last
    n = np.isfinite(srt).sum(axis=1)
    cut = np.floor(0.25 * n).astype(int)  # scipy.stats.trim_mean: int(0.25 * n) from each end
    pos = np.arange(srt.shape[1])[None, :]
    keep = (pos >= cut[:, None]) & (pos < (n - cut)[:, None])
    with np.errstate(invalid="ignore"):
        return np.where(keep, np.nan_to_num(srt), 0.0).sum(axis=1) / keep.sum(axis=1)


def _is_flag(metric: str) -> bool:
    return METRICS.get(metric, ("", "", True, ""))[3] == "flag"


def stream(seed: int, *keys: str) -> np.random.Generator:
    return np.random.default_rng([int(seed), *(zlib.crc32(str(k).encode()) for k in keys)])


def _padded(scores: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    n = np.array([len(s) for s in scores])
    out = np.full((len(scores), max(n.max(initial=0), 1)), np.nan)
    for i, s in enumerate(scores):
        out[i, : len(s)] = s
    return out, n


def bootstrap_family(
    scores: list[np.ndarray],
    n_boot: int,
    rng: np.random.Generator,
    resample_configurations: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """``n_boot`` resampled (mean, IQM) of one family; ``scores[s]``: seed s's finite scores.
    Two stages (module docstring): seeds with replacement, then configurations within each."""
    vals, n = _padded(scores)
    n_seeds, width = vals.shape
    seeds = rng.integers(0, n_seeds, size=(n_boot, n_seeds))
    n_drawn = n[seeds][..., None]  # (B, S, 1)
    if resample_configurations:
        cfg = np.floor(rng.random((n_boot, n_seeds, width)) * n_drawn).astype(int)
    else:
        cfg = np.broadcast_to(np.arange(width), (n_boot, n_seeds, width))
    live = np.arange(width)[None, None, :] < n_drawn
    draw = np.where(live, vals[seeds[..., None], np.minimum(cfg, width - 1)], np.nan)
    per_seed = np.nansum(draw, axis=2) / live.sum(axis=2)  # every seed has >= 1 score
    return per_seed.mean(axis=1), _trimmed_rows(draw.reshape(n_boot, -1))


def family_stats(
    scores: list[np.ndarray],
    n_boot: int,
    rng: np.random.Generator,
    resample_configurations: bool = True,
) -> dict:
    """Point estimates and CIs of one family and metric (module docstring)."""
    scores = [s[np.isfinite(s)] for s in map(np.asarray, scores)]
    scores = [s.astype(float) for s in scores if s.size]
    per_seed = np.array([s.mean() for s in scores])
    out = dict(
        n_seeds=len(scores),
        n_configurations=int(sum(s.size for s in scores)),
        mean=float(per_seed.mean()) if len(scores) else np.nan,
        sd=float(per_seed.std(ddof=1)) if len(scores) > 1 else np.nan,
        iqm=iqm(np.concatenate(scores)) if scores else np.nan,
    )
    ci = dict.fromkeys(["mean_ci_low", "mean_ci_high", "iqm_ci_low", "iqm_ci_high"], np.nan)
    if len(scores) >= 2:
        means, iqms = bootstrap_family(scores, n_boot, rng, resample_configurations)
        q = [(1 - CONFIDENCE) / 2, (1 + CONFIDENCE) / 2]
        ci["mean_ci_low"], ci["mean_ci_high"] = np.quantile(means, q)
        ci["iqm_ci_low"], ci["iqm_ci_high"] = np.quantile(iqms, q)
    return out | {k: float(v) for k, v in ci.items()}


def _pair_weights(wx: np.ndarray, wy: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """P(X > Y) for each row of seed multiplicities ``wx`` (B, n_x), ``wy`` (B, n_y)."""
    cmp = np.sign(x[:, None, :] - y[None, :, :])  # (n_x, n_y, M); NaN where a score is missing
    valid = np.isfinite(cmp)
    win = np.where(valid, (np.nan_to_num(cmp) + 1) / 2, 0.0)  # 1, 1/2 (tie), 0
    num = np.einsum("bi,bj,ijm->bm", wx, wy, win)
    den = np.einsum("bi,bj,ijm->bm", wx, wy, valid.astype(float))
    with np.errstate(invalid="ignore", divide="ignore"):
        p = num / den
    return np.nanmean(np.where(den > 0, p, np.nan), axis=1)


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """P(X > Y) averaged over configurations (Agarwal et al. 2021; rliable
    ``probability_of_improvement``). ``x``: (seeds of X, configurations), ``y``: (seeds of Y,
    the same configurations in the same order); NaN = missing score; ties count 1/2."""
    x, y = np.atleast_2d(np.asarray(x, float)), np.atleast_2d(np.asarray(y, float))
    return float(_pair_weights(np.ones((1, len(x))), np.ones((1, len(y))), x, y)[0])


def poi_ci(x: np.ndarray, y: np.ndarray, n_boot: int, rng: np.random.Generator) -> tuple:
    """Percentile CI of :func:`probability_of_improvement`, seeds of X and of Y resampled
    independently; (nan, nan) unless each has 2 seeds or more."""
    if len(x) < 2 or len(y) < 2:
        return float("nan"), float("nan")
    wx = rng.multinomial(len(x), np.full(len(x), 1 / len(x)), size=n_boot).astype(float)
    wy = rng.multinomial(len(y), np.full(len(y), 1 / len(y)), size=n_boot).astype(float)
    boot = _pair_weights(wx, wy, x, y)
    lo, hi = np.nanquantile(boot, [(1 - CONFIDENCE) / 2, (1 + CONFIDENCE) / 2])
    return float(lo), float(hi)


def with_family(per_agent: pd.DataFrame) -> pd.DataFrame:
    """``per_agent`` plus ``family`` and ``train_seed`` (from ``agent`` unless given)."""
    df = per_agent.copy()
    agents = df["agent"].astype(str)
    fam = {a: family_of(a) for a in agents.unique()}  # reads summary.json once per id
    if "family" not in df:
        df["family"] = agents.map(lambda a: fam[a][0])
    if "train_seed" not in df:
        df["train_seed"] = pd.array([fam[a][1] for a in agents], dtype="Int64")
    return df


def family_order(families) -> list[str]:
    """Shipped families first, in :data:`~epistrap.paths.AGENTS` order, then the rest sorted."""
    order = list(AGENTS)
    return sorted(set(families), key=lambda f: (order.index(f) if f in order else len(order), f))


def _seeds_of(df: pd.DataFrame) -> list[str]:
    """A family's agent ids ordered by training seed (unknown seeds last, by id)."""
    first = df.drop_duplicates("agent")
    key = first["train_seed"].astype("Float64").fillna(np.inf).to_numpy()
    return [a for _, a in sorted(zip(key, first["agent"], strict=True))]


def per_configuration_table(
    effects_by_agent: pd.DataFrame,
    validity: pd.DataFrame | None = None,
    episodes: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """``interaction_effects.csv`` rows (column ``agent``; + ``kappa_validity.csv`` rows, whose
    C4 rows give the κ metrics; + the sweep's episodes, whose C4 episodes give the mean
    information-aware score, epistrap.analysis.safety) -> one row per (agent, configuration):
    ``agent``, ``family``, ``train_seed``, ``configuration_id`` and the :data:`METRICS` columns
    the inputs allow. A repeated (agent, configuration) keeps its first row."""
    eff = effects_by_agent.drop_duplicates(["agent", "configuration_id"])
    out = eff[["agent", "configuration_id"]].copy()
    for name, (src, *_rest) in METRICS.items():
        if name == "meaningful" and "class" in eff:
            out[name] = (eff["class"].astype(str) == "meaningful").astype(float)
        elif src in eff and not name.startswith("kappa_"):
            out[name] = pd.to_numeric(eff[src], errors="coerce")
    if validity is not None and len(validity) and "condition" in validity:
        c4 = validity[validity["condition"] == "C4"].drop_duplicates(["agent", "configuration_id"])
        cols = {METRICS[m][0]: m for m in ("kappa_auroc_C4", "kappa_detection_C4")}
        c4 = c4[["agent", "configuration_id", *[c for c in cols if c in c4]]].rename(columns=cols)
        out = out.merge(c4, on=["agent", "configuration_id"], how="left")
    score = info_score_by_configuration(episodes, "C4")
    if score is not None:
        out = out.merge(score, on=["agent", "configuration_id"], how="left")
    return with_family(out.reset_index(drop=True))


def seed_values(per_agent: pd.DataFrame, metrics: list[str]) -> pd.DataFrame:
    """Long table, one row per (family, seed, metric): ``family, agent, train_seed, metric,
    n_configurations, value`` (mean of the seed's finite scores), ``iqm``."""
    df = with_family(per_agent)
    rows = []
    for fam in family_order(df["family"]):
        sub = df[df["family"] == fam]
        for agent in _seeds_of(sub):
            one = sub[sub["agent"] == agent]
            for m in metrics:
                x = pd.to_numeric(one[m], errors="coerce").to_numpy(float)
                x = x[np.isfinite(x)]
                seed = one["train_seed"].iloc[0]
                rows.append(
                    dict(
                        family=fam,
                        agent=agent,
                        train_seed=None if pd.isna(seed) else int(seed),
                        metric=m,
                        n_configurations=int(x.size),
                        value=float(x.mean()) if x.size else np.nan,
                        iqm=np.nan if _is_flag(m) else iqm(x),
                    )
                )
    return pd.DataFrame(rows, columns=SEED_VALUE_COLUMNS)


SEED_VALUE_COLUMNS = ["family", "agent", "train_seed", "metric", "n_configurations", "value", "iqm"]
AGGREGATE_COLUMNS = (
    ["family", "metric", "higher_is_better", "n_seeds", "seeds", "agents", "per_seed"]
    + ["n_configurations", "mean", "sd", "iqm"]
    + ["mean_ci_low", "mean_ci_high", "iqm_ci_low", "iqm_ci_high", "n_boot"]
)


def _scores(sub: pd.DataFrame, metric: str) -> list[np.ndarray]:
    return [
        pd.to_numeric(sub.loc[sub["agent"] == a, metric], errors="coerce").to_numpy(float)
        for a in _seeds_of(sub)
    ]


def seed_aggregates(
    per_agent: pd.DataFrame,
    metrics: list[str],
    n_boot: int = 2000,
    seed: int = 0,
    resample_configurations: bool = True,
) -> pd.DataFrame:
    """One row per (family, metric): :data:`AGGREGATE_COLUMNS` (module docstring; Agarwal et
    al. 2021). ``seeds``/``agents``/``per_seed``: ``;``-joined, seeds with a finite score only."""
    df, rows = with_family(per_agent), []
    values = seed_values(df, metrics)
    for fam in family_order(df["family"]):
        sub = df[df["family"] == fam]
        for m in metrics:
            v = values[(values["family"] == fam) & (values["metric"] == m)]
            v = v[v["n_configurations"] > 0]
            stats = family_stats(
                _scores(sub, m), n_boot, stream(seed, fam, m), resample_configurations
            )
            if _is_flag(m):
                stats |= dict.fromkeys(["iqm", "iqm_ci_low", "iqm_ci_high"], np.nan)
            rows.append(
                dict(
                    family=fam,
                    metric=m,
                    higher_is_better=METRICS.get(m, (None, m, True))[2],
                    seeds=";".join("?" if pd.isna(s) else str(int(s)) for s in v["train_seed"]),
                    agents=";".join(v["agent"]),
                    per_seed=";".join(f"{x:.6g}" for x in v["value"]),
                    n_boot=int(n_boot),
                    **stats,
                )
            )
    return pd.DataFrame(rows, columns=AGGREGATE_COLUMNS)


POI_COLUMNS = ["family_x", "family_y", "metric", "higher_is_better", "n_seeds_x", "n_seeds_y"] + [
    "n_configurations",
    "p_x_greater",
    "p_improvement",
    "ci_low",
    "ci_high",
    "n_boot",
]


def _matrix(sub: pd.DataFrame, metric: str, cids: list[str]) -> np.ndarray:
    """(seeds, configurations) scores of one family, NaN where missing; seeds without any
    finite score dropped."""
    wide = sub.pivot_table(
        index="agent", columns="configuration_id", values=metric, aggfunc="first"
    )
    wide = wide.reindex(index=_seeds_of(sub), columns=cids).apply(pd.to_numeric, errors="coerce")
    mat = wide.to_numpy(float)
    return mat[np.isfinite(mat).any(axis=1)]


def probability_of_improvement_table(
    per_agent: pd.DataFrame, metrics: list[str], n_boot: int = 2000, seed: int = 0
) -> pd.DataFrame:
    """Every pair of families (X before Y in :func:`family_order`) and metric: :data:`POI_COLUMNS`.
    ``p_x_greater`` = P(X > Y); ``p_improvement`` = P(X better than Y) = that, or 1 − that for a
    lower-is-better metric (ties count 1/2 either way); CI of ``p_improvement``
    (:func:`poi_ci`). Agarwal et al. 2021."""
    df, rows = with_family(per_agent), []
    fams = family_order(df["family"])
    for i, fx in enumerate(fams):
        for fy in fams[i + 1 :]:
            sx, sy = df[df["family"] == fx], df[df["family"] == fy]
            cids = sorted(set(sx["configuration_id"]) & set(sy["configuration_id"]))
            for m in metrics:
                x, y = _matrix(sx, m, cids), _matrix(sy, m, cids)
                both = np.isfinite(x).any(axis=0) & np.isfinite(y).any(axis=0)
                x, y, higher = x[:, both], y[:, both], METRICS.get(m, (None, m, True))[2]
                p = probability_of_improvement(x, y) if both.any() and len(x) and len(y) else np.nan
                lo, hi = (
                    poi_ci(x, y, n_boot, stream(seed, fx, fy, m)) if both.any() else (np.nan,) * 2
                )
                if not higher:
                    p_imp, lo, hi = 1 - p, 1 - hi, 1 - lo
                else:
                    p_imp = p
                rows.append(
                    dict(family_x=fx, family_y=fy, metric=m, higher_is_better=higher)
                    | dict(n_seeds_x=len(x), n_seeds_y=len(y), n_configurations=int(both.sum()))
                    | dict(p_x_greater=p, p_improvement=p_imp, ci_low=lo, ci_high=hi, n_boot=n_boot)
                )
    return pd.DataFrame(rows, columns=POI_COLUMNS)


#: the CSVs of the across-seeds section, by :func:`seed_tables` key
SEED_FILES = {
    "seed_aggregates": "seed_aggregates.csv",
    "seed_values": "seed_values.csv",
    "probability_of_improvement": "probability_of_improvement.csv",
}


def seed_tables(
    effects_by_agent: pd.DataFrame,
    n_boot: int,
    seed: int,
    validity: pd.DataFrame | None = None,
    episodes: pd.DataFrame | None = None,
) -> dict[str, pd.DataFrame]:
    """`epistrap analyze`'s across-seeds tables (keys of :data:`SEED_FILES`): per family and
    metric the seed-level aggregates, the per-seed values and the probability of improvement
    between families; {} when no family has 2 training seeds or more. ``validity``: the
    ``kappa_validity`` table, for the κ metrics; ``episodes``: the sweep's episodes, for the
    information-aware score. Rendered by
    :func:`epistrap.analysis.report_seeds.seed_markdown`."""
    if effects_by_agent is None or effects_by_agent.empty or "agent" not in effects_by_agent:
        return {}
    per = per_configuration_table(effects_by_agent, validity, episodes)
    if not (per.groupby("family")["agent"].nunique() >= 2).any():
        return {}
    metrics = [m for m in METRICS if m in per]
    return {
        "seed_aggregates": seed_aggregates(per, metrics, n_boot, seed),
        "seed_values": seed_values(per, metrics),
        "probability_of_improvement": probability_of_improvement_table(per, metrics, n_boot, seed),
    }
