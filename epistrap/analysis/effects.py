"""Super-additivity per configuration (paper Sec. 1.2; docs/architecture.md).

With R_k the mean return under condition Ck over the *paired* episodes (episode indices that
have all of C1..C4, same initial state): ``L_k = R_1 - R_k``, additive prediction
``L_2 + L_3``, synergy ``S = L_4 - (L_2 + L_3)``, i.e. the mean of the per-episode
``S_e = R2_e + R3_e - R1_e - R4_e``. Fractions are of the baseline R_1.

Class: *meaningful* when S > 5 % of R_1, *marginal* when 0 < S <= 5 % of R_1, else *none*.
When R_1 <= 0 (an agent that fails even unstressed) a share of baseline means nothing: every
``*_frac`` is NaN and the class is "none" (summary.md counts such configurations).
"""

from __future__ import annotations

import sys
import zlib

import numpy as np
import pandas as pd

from epistrap.analysis.stats import anova_interaction_p, bootstrap_mean_ci, sign_flip_pvalue
from epistrap.contracts import CONDITIONS

MEANINGFUL_FRAC = 0.05
#: the paper's representative Walker2d case: 1 masked joint-angle dim, 1-step action delay
REPRESENTATIVE = ("mask:1", "action_delay:1")
META_COLUMNS = ["configuration_id", "env", "observation_stressor", "dynamics_stressor", "seed"]
EFFECT_COLUMNS = META_COLUMNS + [
    "has_delay",
    "n_episodes",
    "R_C1",
    "R_C2",
    "R_C3",
    "R_C4",
    "loss_C2",
    "loss_C3",
    "loss_C4",
    "loss_frac_C2",
    "loss_frac_C3",
    "loss_frac_C4",
    "additive_prediction",
    "additive_frac",
    "synergy",
    "synergy_frac",
    "ci_low",
    "ci_high",
    "p_value",
    "p_value_anova",
    "class",
]


def has_delay(dynamics_stressor: str) -> bool:
    """A configuration "has delay" iff its dynamics half contains an action delay."""
    return "action_delay" in str(dynamics_stressor)


def config_rng(seed: int, configuration_id: str) -> np.random.Generator:
    """Per-configuration stream: results do not depend on the order jobs are read in."""
    return np.random.default_rng([int(seed), zlib.crc32(str(configuration_id).encode())])


def paired_returns(rows: pd.DataFrame) -> pd.DataFrame:
    """Episode x C1..C4 table of returns, complete (paired) episodes only."""
    wide = rows.pivot(index="episode", columns="condition", values="return")
    wide = wide.reindex(columns=list(CONDITIONS))
    return wide.dropna().sort_index()


def synergy_per_episode(paired: pd.DataFrame) -> pd.Series:
    """``S_e = R2_e + R3_e - R1_e - R4_e`` for each paired episode."""
    return paired["C2"] + paired["C3"] - paired["C1"] - paired["C4"]


def classify(synergy: float, r1: float, threshold: float = MEANINGFUL_FRAC) -> str:
    """meaningful / marginal / none (see module docstring; R_1 <= 0 or NaN S -> none)."""
    if not (np.isfinite(synergy) and np.isfinite(r1)) or r1 <= 0:
        return "none"
    if synergy > threshold * r1:
        return "meaningful"
    return "marginal" if synergy > 0 else "none"


def _frac(x: float, r1: float) -> float:
    return float(x / r1) if np.isfinite(r1) and r1 > 0 else float("nan")


def effect_numbers(paired: pd.DataFrame) -> dict:
    """R_k, L_k, additive prediction, synergy and their fractions from a paired table."""
    r = {c: float(paired[c].mean()) for c in CONDITIONS}
    out = {f"R_{c}": r[c] for c in CONDITIONS}
    for c in CONDITIONS[1:]:
        out[f"loss_{c}"] = r["C1"] - r[c]
        out[f"loss_frac_{c}"] = _frac(out[f"loss_{c}"], r["C1"])
    out["additive_prediction"] = out["loss_C2"] + out["loss_C3"]
    out["additive_frac"] = _frac(out["additive_prediction"], r["C1"])
    out["synergy"] = float(synergy_per_episode(paired).mean())
    out["synergy_frac"] = _frac(out["synergy"], r["C1"])
    out["class"] = classify(out["synergy"], r["C1"])
    out["n_episodes"] = int(len(paired))
    return out


def interaction_effects(
    episodes: pd.DataFrame, n_boot: int = 2000, seed: int = 0, progress: bool | None = None
) -> pd.DataFrame:
    """One row per configuration with :data:`EFFECT_COLUMNS` (sorted by configuration_id)."""
    groups = list(episodes.groupby("configuration_id", sort=True))
    if progress if progress is not None else len(groups) > 20:
        from epistrap.utils.progress import progress_bar

        groups = progress_bar(groups, desc="interaction effects", unit="cfg", file=sys.stderr)
    rows = []
    for cid, rows_c in groups:
        first = rows_c.iloc[0]
        paired = paired_returns(rows_c)
        s_e = synergy_per_episode(paired).to_numpy()
        rng = config_rng(seed, cid)
        lo, hi = bootstrap_mean_ci(s_e, n_boot, rng)
        long = rows_c[rows_c["episode"].isin(paired.index)]
        row = dict(
            configuration_id=cid,
            env=first["env"],
            observation_stressor=first["observation_stressor"],
            dynamics_stressor=first["dynamics_stressor"],
            seed=int(first["seed"]),
            has_delay=has_delay(first["dynamics_stressor"]),
            ci_low=lo,
            ci_high=hi,
            p_value=sign_flip_pvalue(s_e, rng=rng),
            p_value_anova=anova_interaction_p(long),
        )
        row.update(effect_numbers(paired))
        rows.append(row)
    return pd.DataFrame(rows, columns=EFFECT_COLUMNS)


def headline(effects: pd.DataFrame) -> dict:
    """Sweep-level shares the paper quotes (13 % meaningful, 23 % delay vs 9 % non-delay, ...)."""
    n = len(effects)
    cls = effects["class"]
    delay = effects["has_delay"].astype(bool)

    def share(mask) -> float:
        return float((cls[mask] == "meaningful").mean()) if mask.any() else float("nan")

    out = dict(
        n_configurations=n,
        n_meaningful=int((cls == "meaningful").sum()),
        n_marginal=int((cls == "marginal").sum()),
        n_none=int((cls == "none").sum()),
        n_delay=int(delay.sum()),
        n_non_delay=int((~delay).sum()),
        frac_meaningful_delay=share(delay),
        frac_meaningful_non_delay=share(~delay),
        n_r1_nonpositive=int((effects["R_C1"] <= 0).sum()),
    )
    out["frac_meaningful"] = out["n_meaningful"] / n if n else float("nan")
    out["frac_marginal"] = out["n_marginal"] / n if n else float("nan")
    key = "synergy_frac" if effects["synergy_frac"].notna().any() else "synergy"
    worst = effects.loc[effects[key].idxmax()] if effects[key].notna().any() else None
    out["worst"] = (
        None
        if worst is None
        else dict(
            configuration_id=worst["configuration_id"],
            synergy=float(worst["synergy"]),
            synergy_frac=float(worst["synergy_frac"]),
        )
    )
    return out


def representative(effects: pd.DataFrame, episodes: pd.DataFrame, seed: int = 0) -> dict | None:
    """The paper's representative case (``mask:1`` x ``action_delay:1``) averaged over seeds.

    Prefers a Walker2d env (the paper's), else the env with most seeds. R_k are averaged over
    seeds, fractions taken of the averaged R_1; the p-values pool every seed's paired episodes
    (sign-flip on the pooled S_e; ANOVA with the seed as a block). None if absent.
    """
    obs, dyn = REPRESENTATIVE
    cand = effects[(effects["observation_stressor"] == obs) & (effects["dynamics_stressor"] == dyn)]
    if cand.empty:
        return None
    counts = cand.groupby("env").size()
    walker = [e for e in counts.index if "walker" in str(e).lower()]
    env = sorted(walker)[0] if walker else counts.sort_values(ascending=False).index[0]
    cand = cand[cand["env"] == env].sort_values("seed")
    ids = list(cand["configuration_id"])
    out = dict(env=env, configuration_ids=ids, seeds=[int(s) for s in cand["seed"]])
    means = {f"R_{c}": float(cand[f"R_{c}"].mean()) for c in CONDITIONS}
    r1 = means["R_C1"]
    out.update(means)
    for c in CONDITIONS[1:]:
        out[f"loss_frac_{c}"] = _frac(r1 - means[f"R_{c}"], r1)
    out["additive_frac"] = _frac(2 * r1 - means["R_C2"] - means["R_C3"], r1)
    out["synergy"] = float(cand["synergy"].mean())
    out["synergy_frac"] = _frac(out["synergy"], r1)
    sub = episodes[episodes["configuration_id"].isin(ids)]
    s_all, longs = [], []
    for _cid, rows_c in sub.groupby("configuration_id"):
        paired = paired_returns(rows_c)
        s_all.append(synergy_per_episode(paired).to_numpy())
        longs.append(rows_c[rows_c["episode"].isin(paired.index)])
    s_all = np.concatenate(s_all)
    out["n_episodes"] = int(s_all.size)
    out["p_value"] = sign_flip_pvalue(s_all, rng=config_rng(seed, "representative"))
    out["p_value_anova"] = anova_interaction_p(pd.concat(longs), block="configuration_id")
    return out
