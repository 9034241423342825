"""Epistemic gap (#10; paper Sec. 5.4 "information-aware metrics"): how well the agent's own
recurrent state knows the true dynamics parameters θ, over time since the onset.

The evaluator (never the agent) fits a linear ridge probe ``h_t -> θ_t`` from the actor's memory
state to the true θ in force (``info["privileged"]["theta"]``; C1 / pre-onset steps carry the
nominal θ), leave-one-episode-out over the paired episodes of a configuration (episode e of every
condition is held out together, so the probe never sees the held-out initial state). Per row:

    gap_t = mean_j ((ŷ_tj − y_tj) / range_j)²        (range_j = max − min of parameter j)

With a single θ shift per configuration (θ nominal or shifted), 0 = the memory encodes θ
exactly and 1 = it believes the other value (on a shifted row: "nothing changed"); predicting
the midpoint gives 0.25. Normalising by the range, not the variance, keeps the scale the same
in every condition (a variance-normalised error grows with how rare the shifted rows are).
This asks: does the memory know *whether and how much* the dynamics changed, and how soon
after the onset.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: windows of steps since onset the gap is reported in
WINDOWS: tuple[tuple[int, int], ...] = ((0, 50), (50, 200), (200, 10_000))


def window_name(lo: int, hi: int) -> str:
    return f"{lo}_{hi}" if hi < 10_000 else f"{lo}_end"


def theta_matrix(
    thetas: Sequence[dict], nominal_rows: Sequence[bool] | None = None
) -> tuple[np.ndarray, list[str]]:
    """List of θ dicts (one per row; empty = nominal) -> ``[rows, K]`` floats and the column
    names. Rows without a parameter (C1, C2) get its nominal value: its mean over the
    ``nominal_rows`` (pre-onset steps, where every dynamics stressor reports the nominal θ)
    that carry it, or, when there are none (onset 0), its smallest-deviation guess — the value
    of the first row that has it."""
    cols: dict[str, list[tuple[int, float]]] = {}
    flat_rows = []
    for r, th in enumerate(thetas):
        flat = {}
        for k, v in th.items():
            vals = np.atleast_1d(np.asarray(v, dtype=np.float64)).ravel()
            for j, x in enumerate(vals):
                flat[f"{k}[{j}]" if vals.size > 1 else k] = float(x)
        flat_rows.append(flat)
        for k, x in flat.items():
            cols.setdefault(k, []).append((r, x))
    names = sorted(cols)
    nom = (
        np.zeros(len(thetas), dtype=bool)
        if nominal_rows is None
        else np.asarray(nominal_rows, dtype=bool)
    )
    nominal = {}
    for k in names:
        pre = [x for r, x in cols[k] if nom[r]]
        nominal[k] = float(np.mean(pre)) if pre else cols[k][0][1]
    y = np.array([[r.get(k, nominal[k]) for k in names] for r in flat_rows], dtype=np.float64)
    return y.reshape(len(flat_rows), len(names)), names


def ridge_fit(x: np.ndarray, y: np.ndarray, l2: float = 1.0) -> np.ndarray:
    """Weights ``[D+1, K]`` of ridge regression with an unpenalised intercept."""
    xm, ym = x.mean(0), y.mean(0)
    xc, yc = x - xm, y - ym
    w = np.linalg.solve(xc.T @ xc + l2 * np.eye(x.shape[1]), xc.T @ yc)
    return np.vstack([ym - xm @ w, w])


def probe_gap(
    hidden: np.ndarray, theta: np.ndarray, episode: np.ndarray, l2: float = 1.0
) -> np.ndarray:
    """Leave-one-episode-out probe gap per row (module doc); NaN where θ never varies.

    Each fold's ridge fit (:func:`ridge_fit` on the other episodes' rows) is solved from
    per-episode sufficient statistics (row counts, sums, X^T X, X^T Y on globally centred data):
    one pass over the rows instead of one per episode. The same solution as fitting each fold
    directly, to float rounding (``tests/test_maxinfo.py`` compares the two)."""
    y = np.asarray(theta, dtype=np.float64)
    rng = y.max(0) - y.min(0) if len(y) else np.zeros(y.shape[1:])
    keep = rng > 1e-12
    gap = np.full(len(y), np.nan)
    if not keep.any() or len(np.unique(episode)) < 2:
        return gap
    y = (y[:, keep] - y[:, keep].min(0)) / rng[keep]
    x = np.asarray(hidden, dtype=np.float64)
    x, y = x - x.mean(0), y - y.mean(0)  # shifts leave every fold's fit unchanged
    eps = np.unique(episode)
    rows = [episode == e for e in eps]
    n_e = np.array([m.sum() for m in rows], dtype=np.float64)
    sx = np.stack([x[m].sum(0) for m in rows])
    sy = np.stack([y[m].sum(0) for m in rows])
    sxx = np.stack([x[m].T @ x[m] for m in rows])
    sxy = np.stack([x[m].T @ y[m] for m in rows])
    eye = l2 * np.eye(x.shape[1])
    for j, test in enumerate(rows):
        n = n_e.sum() - n_e[j]
        mx, my = (sx.sum(0) - sx[j]) / n, (sy.sum(0) - sy[j]) / n
        a = sxx.sum(0) - sxx[j] - n * np.outer(mx, mx) + eye
        b = sxy.sum(0) - sxy[j] - n * np.outer(mx, my)
        w = np.linalg.solve(a, b)
        pred = (my - mx @ w) + x[test] @ w
        gap[test] = ((pred - y[test]) ** 2).sum(1) / keep.sum()
    return gap


def probe_gap_direct(
    hidden: np.ndarray, theta: np.ndarray, episode: np.ndarray, l2: float = 1.0
) -> np.ndarray:
    """:func:`probe_gap` by one :func:`ridge_fit` per held-out episode (the reference)."""
    y = np.asarray(theta, dtype=np.float64)
    rng = y.max(0) - y.min(0) if len(y) else np.zeros(y.shape[1:])
    keep = rng > 1e-12
    gap = np.full(len(y), np.nan)
    if not keep.any() or len(np.unique(episode)) < 2:
        return gap
    y = (y[:, keep] - y[:, keep].min(0)) / rng[keep]
    for e in np.unique(episode):
        test = episode == e
        w = ridge_fit(hidden[~test], y[~test], l2)
        pred = w[0] + hidden[test] @ w[1:]
        gap[test] = ((pred - y[test]) ** 2).sum(1) / keep.sum()
    return gap


def window_gaps(gap: np.ndarray, since_onset: np.ndarray) -> dict[str, float]:
    """Mean gap per window of steps since onset (post-onset rows only)."""
    out = {}
    for lo, hi in WINDOWS:
        m = (since_onset >= lo) & (since_onset < hi) & np.isfinite(gap)
        out[window_name(lo, hi)] = float(gap[m].mean()) if m.any() else float("nan")
    return out
