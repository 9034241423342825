"""PNG figures (paper Figure 2 and the Sec. 1.2 sweep), rendered to bytes.

Figures are built on ``matplotlib.figure.Figure`` with the Agg canvas, never ``pyplot``, so
calling them from a notebook neither switches its backend nor leaks open figures. Each function
returns PNG bytes; :func:`epistrap.analysis.run_analyze` writes them atomically.
"""

from __future__ import annotations

import io
from collections.abc import Sequence

import numpy as np
import pandas as pd

from epistrap.contracts import CONDITIONS
from epistrap.contracts import REGIME_NAMES as REGIMES

COLORS = {"C1": "tab:blue", "C2": "tab:orange", "C3": "tab:green", "C4": "tab:red"}
LABELS = {
    "C1": "C1 standard",
    "C2": "C2 observation half",
    "C3": "C3 dynamics half",
    "C4": "C4 both",
}
REGIME_COLORS = {"low": "#2ca02c", "transition": "#ffbf00", "high": "#d62728"}


def _figure(width: float, height: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", bbox_inches="tight")
    return buf.getvalue()


def placeholder(title: str, message: str) -> bytes:
    """A figure that says why there is nothing to draw (the file still exists)."""
    fig = _figure(6, 3)
    ax = fig.add_subplot()
    ax.axis("off")
    ax.set_title(title)
    ax.text(0.5, 0.5, message, ha="center", va="center", wrap=True, transform=ax.transAxes)
    return _png(fig)


def pick_traced(
    trace: pd.DataFrame, preferred: Sequence[str], fallback: Sequence[str]
) -> tuple | None:
    """(configuration_id, episode) of the first traced episode, trying ``preferred`` ids, then
    ``fallback`` ids; an episode traced under all of C1..C4 wins over a partial one."""
    for cid in list(preferred) + list(fallback):
        tr = trace[trace["configuration_id"] == cid]
        if tr.empty:
            continue
        conds = tr.groupby("episode")["condition"].nunique().sort_index()
        full = conds[conds == len(CONDITIONS)]
        return cid, int((full if len(full) else conds).index[0])
    return None


def figure2_replica(
    trace: pd.DataFrame,
    cid: str,
    episode: int,
    onset: float,
    tau_low: float,
    tau_high: float,
    title: str,
) -> bytes:
    """Panel A: V_x over t for C1..C4; panel B: κ over t with τ_low/τ_high regime bands."""
    tr = trace[(trace["configuration_id"] == cid) & (trace["episode"] == episode)]
    fig = _figure(10, 6.5)
    ax_v, ax_k = fig.subplots(2, 1, sharex=True)
    for cond in CONDITIONS:
        g = tr[tr["condition"] == cond].sort_values("t")
        if g.empty:
            continue
        ax_v.plot(g["t"], g["vx"], color=COLORS[cond], lw=1.2, label=LABELS[cond])
        ax_k.plot(g["t"], g["kappa"], color=COLORS[cond], lw=1.2, label=LABELS[cond])
    k_max = float(np.nanmax(tr["kappa"])) if tr["kappa"].notna().any() else tau_high
    top = max(1.05 * k_max, 1.5 * tau_high, tau_high + 0.1)
    bands = (
        ("low", 0.0, tau_low, f"Low κ < {tau_low:g}"),
        ("transition", tau_low, tau_high, f"Transition {tau_low:g} ≤ κ ≤ {tau_high:g}"),
        ("high", tau_high, top, f"High κ > {tau_high:g}"),
    )
    for name, lo, hi, label in bands:
        ax_k.axhspan(lo, hi, color=REGIME_COLORS[name], alpha=0.12, lw=0, label=label)
    ax_k.set_ylim(0, top)
    for ax in (ax_v, ax_k):
        ax.axvline(onset, color="k", ls="--", lw=1, label=f"onset t = {onset:g}")
        ax.grid(alpha=0.3)
    ax_v.set_ylabel("forward velocity $V_x$")
    ax_v.set_title("(A) temporal performance", loc="left")
    ax_k.set_ylabel("κ")
    ax_k.set_xlabel("step t")
    ax_k.set_title("(B) κ, compound uncertainty coefficient", loc="left")
    ax_v.legend(loc="best", fontsize=8)
    ax_k.legend(loc="upper left", fontsize=7, ncol=2)
    fig.suptitle(title, fontsize=10)
    return _png(fig)


def _heatmap_panel(ax, env: str, tab: pd.DataFrame, vmax: float):
    """One env's observation x dynamics panel with the value in each cell; the image."""
    data = np.ma.masked_invalid(tab.to_numpy(dtype=float))
    im = ax.imshow(data, cmap="RdBu_r", vmin=-vmax, vmax=vmax, aspect="auto")
    ax.set_facecolor("0.85")
    ax.set_xticks(
        range(tab.shape[1]), [c or "none" for c in tab.columns], rotation=35, ha="right",
        fontsize=8,
    )  # fmt: skip
    ax.set_yticks(range(tab.shape[0]), [r or "none" for r in tab.index], fontsize=8)
    for i in range(tab.shape[0]):
        for j in range(tab.shape[1]):
            v = tab.iat[i, j]
            txt = "n/a" if not np.isfinite(v) else f"{100 * v:+.1f} %"
            color = "white" if np.isfinite(v) and abs(v) > 0.6 * vmax else "black"
            ax.text(j, i, txt, ha="center", va="center", fontsize=7, color=color)
    ax.set_xlabel("dynamics half")
    ax.set_title(env, fontsize=9)
    return im


def synergy_heatmap(effects: pd.DataFrame, title_prefix: str = "") -> bytes:
    """Observation half x dynamics half, mean synergy_frac over seeds, one panel per env."""
    from matplotlib.ticker import PercentFormatter

    if effects["synergy_frac"].notna().sum() == 0:
        return placeholder("synergy heatmap", "no configuration has R_C1 > 0")
    envs = sorted(effects["env"].astype(str).unique())
    tables = [
        effects[effects["env"] == e].pivot_table(
            index="observation_stressor", columns="dynamics_stressor", values="synergy_frac",
            aggfunc="mean", dropna=False,
        )
        for e in envs
    ]  # fmt: skip
    peaks = [float(np.nanmax(np.abs(t.to_numpy()))) if t.notna().any().any() else 0.0
             for t in tables]  # fmt: skip
    vmax = max(0.05, max(peaks))
    n_rows = max(t.shape[0] for t in tables)
    n_cols = sum(t.shape[1] for t in tables)
    fig = _figure(max(5.0, 1.1 * n_cols + 2.5 * len(envs)), max(3.0, 0.55 * n_rows + 1.8))
    axes = np.atleast_1d(fig.subplots(1, len(envs), squeeze=False)[0])
    im = None
    for ax, env, tab in zip(axes, envs, tables, strict=False):
        im = _heatmap_panel(ax, env, tab, vmax)
    axes[0].set_ylabel("observation half")
    fig.colorbar(im, ax=list(axes), label="synergy S, % of R_C1 (mean over seeds)", shrink=0.9,
                 format=PercentFormatter(xmax=1))  # fmt: skip
    fig.suptitle(
        f"{title_prefix}Super-additivity: S = L4 − (L2 + L3) as a share of baseline", fontsize=10
    )
    return _png(fig)


def kappa_bars(by_condition: pd.DataFrame) -> bytes:
    """Post-onset κ mean per condition with 95 % CI (paper's means as markers) + occupancy."""
    fig = _figure(10, 4)
    ax_k, ax_o = fig.subplots(1, 2)
    x = np.arange(len(by_condition))
    mean = by_condition["kappa_mean"].to_numpy(dtype=float)
    err = np.vstack([mean - by_condition["kappa_ci_low"], by_condition["kappa_ci_high"] - mean])
    err = np.nan_to_num(np.clip(err, 0, None))
    ax_k.bar(
        x,
        np.nan_to_num(mean),
        yerr=err,
        capsize=4,
        color=[COLORS[c] for c in by_condition["condition"]],
        label="this sweep",
    )
    ax_k.scatter(
        x, by_condition["paper_kappa_mean"], marker="D", color="k", zorder=3, label="paper (Fig. 2)"
    )
    ax_k.set_xticks(x, by_condition["condition"])
    ax_k.set_ylabel("post-onset κ mean (95 % CI)")
    ax_k.legend(fontsize=8)
    ax_k.set_title("κ by condition", loc="left")
    bottom = np.zeros(len(x))
    for r in REGIMES:
        v = np.nan_to_num(by_condition[f"occupancy_{r}"].to_numpy(dtype=float))
        ax_o.bar(x, v, bottom=bottom, color=REGIME_COLORS[r], label=r)
        bottom += v
    ax_o.set_xticks(x, by_condition["condition"])
    ax_o.set_ylim(0, 1)
    ax_o.set_ylabel("share of post-onset steps")
    ax_o.legend(fontsize=8, title="regime")
    ax_o.set_title("regime occupancy (traced episodes)", loc="left")
    return _png(fig)


def loss_bars(effects: pd.DataFrame) -> bytes:
    """Observed C4 loss vs the additive prediction (shares of baseline), sorted by observed."""
    df = effects.dropna(subset=["loss_frac_C4", "additive_frac"])
    if df.empty:
        return placeholder("losses", "no configuration has R_C1 > 0")
    df = df.sort_values("loss_frac_C4", ascending=False)
    n = len(df)
    fig = _figure(min(18.0, max(6.0, 0.3 * n + 2)), 4.5)
    ax = fig.add_subplot()
    x = np.arange(n)
    w = 0.4
    ax.bar(x - w / 2, 100 * df["loss_frac_C4"], w, color="tab:red", label="observed L4 (C4)")
    ax.bar(x + w / 2, 100 * df["additive_frac"], w, color="0.6", label="additive L2 + L3")
    if n <= 40:
        ax.set_xticks(x, df["configuration_id"], rotation=90, fontsize=7)
    else:
        ax.set_xticks([])
        ax.set_xlabel(f"{n} configurations, sorted by observed loss")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_ylabel("loss, % of baseline R_C1")
    ax.legend(fontsize=8)
    ax.set_title("Observed compound loss vs additive prediction", loc="left")
    return _png(fig)


#: the paper's representative losses (Sec. 1.2): PO alone, dynamics alone, additive, observed
PAPER_REP = {
    "L2 (PO alone)": 0.19,
    "L3 (dynamics alone)": 0.27,
    "additive L2 + L3": 0.46,
    "observed L4": 0.77,
}


def agents_representative(reps: dict) -> bytes:
    """Representative-case losses (shares of each agent's own R_C1) per agent, beside the paper."""
    names = [a for a, r in reps.items() if r is not None]
    if not names:
        return placeholder("agents", "no agent has the representative configuration")
    rows = {
        a: [
            reps[a]["loss_frac_C2"],
            reps[a]["loss_frac_C3"],
            reps[a]["additive_frac"],
            reps[a]["loss_frac_C4"],
        ]
        for a in names
    }
    rows["paper"] = list(PAPER_REP.values())
    fig = _figure(max(6.0, 1.6 * len(rows) + 2), 4.2)
    ax = fig.add_subplot()
    x, w = np.arange(len(rows)), 0.2
    colors = ("tab:blue", "tab:orange", "0.6", "tab:red")
    for k, (label, color) in enumerate(zip(PAPER_REP, colors, strict=False)):
        ax.bar(x + (k - 1.5) * w, [100 * rows[a][k] for a in rows], w, color=color, label=label)
    ax.set_xticks(x, list(rows))
    ax.axhline(0, color="k", lw=0.8)
    ax.set_ylabel("loss, % of the agent's R_C1")
    ax.legend(fontsize=8, ncol=2)
    ax.set_title("Representative case (mask:1 × action_delay:1) by agent", loc="left")
    return _png(fig)


def kappa_vs_loss(per_agent: dict) -> bytes:
    """Configuration-mean post-onset κ against the loss fraction, C2..C4, one colour per condition
    and one marker per agent: does κ track harm?"""
    fig = _figure(6.0, 4.5)
    ax = fig.add_subplot()
    markers, colors = "osD^v<>", {"C2": "tab:blue", "C3": "tab:orange", "C4": "tab:red"}
    drawn = False
    for (agent, (effects, by_cfg)), mk in zip(per_agent.items(), markers, strict=False):
        for cond, color in colors.items():
            k = by_cfg[by_cfg["condition"] == cond].set_index("configuration_id")["kappa_mean"]
            loss = effects.set_index("configuration_id")[f"loss_frac_{cond}"]
            both = pd.concat([k, loss], axis=1, join="inner").dropna()
            if both.empty:
                continue
            drawn = True
            ax.scatter(
                both.iloc[:, 0],
                100 * both.iloc[:, 1],
                s=18,
                marker=mk,
                color=color,
                alpha=0.7,
                label=f"{agent} {cond}" if len(per_agent) > 1 else cond,
            )
    if not drawn:
        return placeholder("κ vs loss", "no configuration with both κ and a loss")
    ax.set_xlabel("post-onset κ (configuration mean)")
    ax.set_ylabel("loss, % of R_C1")
    ax.axhline(0, color="k", lw=0.6)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("Does κ track harm?", loc="left")
    return _png(fig)


def leaderboard(table: pd.DataFrame) -> bytes:
    """Observed L4 per suite level, one bar per agent (95 % CI), S as a marker above each bar."""
    df = table.dropna(subset=["L4"])
    if df.empty:
        return placeholder("leaderboard", "no agent has a configuration with R_C1 > 0")
    suites, agents = list(dict.fromkeys(df["suite"])), list(dict.fromkeys(df["agent"]))
    fig = _figure(max(7.0, 0.6 * len(suites) * max(1, len(agents)) + 4), 4.5)
    ax = fig.add_subplot()
    w = 0.8 / len(agents)
    for j, agent in enumerate(agents):
        d = df[df["agent"] == agent].set_index("suite").reindex(suites)
        x = np.arange(len(suites)) - 0.4 + w * (j + 0.5)
        err = np.vstack([d["L4"] - d["L4_ci_low"], d["L4_ci_high"] - d["L4"]]).clip(min=0)
        ax.bar(x, 100 * d["L4"], w, yerr=100 * np.nan_to_num(err), capsize=2, label=agent)
        ax.plot(x, 100 * d["S"], "k_", ms=10)
    ax.set_xticks(np.arange(len(suites)), suites, rotation=20, fontsize=8)
    ax.axhline(0, color="k", lw=0.8)
    ax.set_ylabel("observed L4, % of R_C1 (— : S)")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    ax.set_title("Leaderboard: compound loss per suite level", loc="left")
    return _png(fig)
