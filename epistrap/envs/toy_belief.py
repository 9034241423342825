"""Exact Bayes filter over the joint (s, θ) grid of the Figure-1 toy robot (``toy_robot.py``).

Generative model shared with the env (so the filter is exact, not an approximation):
- position s ∈ {0, …, S−1}; hidden θ = (wheel efficiency η, action delay d) on a finite grid.
- step index t (0-based, as in ``stressors.py``): the applied command is u_t = a_t before onset
  and a_{t−d} from onset on (a_k = 0 for k < 0); the efficiency is η_nominal before onset and η
  from onset on. The displacement k has mean η·u: stochastic rounding of η·u (floor w.p. 1−frac,
  ceil w.p. frac) convolved with slip noise {−1: p/2, 0: 1−p, +1: p/2}; walls clip s' to [0, S−1].
- reading z ∈ {0, …, S−1} with P(z | s) ∝ exp(−(z−s)²/(2σ²)); a dropped reading carries no
  information (drops are independent of s and θ), so the update is skipped.

Delay handling: the filter knows the commanded actions (the agent's own), i.e. the action queue,
but not d: d is part of θ. So each θ-hypothesis applies its own a_{t−d} from the known history and
the joint stays exact without augmenting the state. What the filter knows: the onset time, the
nominal θ before onset, and that at onset θ is redrawn from ``theta_prior`` (uniform over the grid
by default), i.e. "a fault may happen at onset, of unknown kind"; p_slip, σ and the initial-cell
range. It does not know the true shift or delay.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def displacement_offsets(max_speed: float, max_eta: float) -> np.ndarray:
    """Integer displacements the model can produce: −K … K with K = ceil(max|η·u|) + 2."""
    K = int(math.ceil(max_speed * max_eta)) + 2
    return np.arange(-K, K + 1)


def displacement_pmf(mean_disp: np.ndarray, p_slip: float, offsets: np.ndarray) -> np.ndarray:
    """``[J]`` mean displacements η·u -> ``[J, len(offsets)]`` pmf over ``offsets``."""
    mean_disp = np.atleast_1d(np.asarray(mean_disp, dtype=np.float64))
    K = -int(offsets[0])
    base = np.floor(mean_disp)
    frac = mean_disp - base
    pmf = np.zeros((len(mean_disp), len(offsets)))
    rows = np.arange(len(mean_disp))
    for e, w in ((-1, p_slip / 2), (0, 1.0 - p_slip), (1, p_slip / 2)):
        np.add.at(pmf, (rows, base.astype(int) + e + K), (1.0 - frac) * w)
        np.add.at(pmf, (rows, base.astype(int) + 1 + e + K), frac * w)
    return pmf


def shift_with_walls(b: np.ndarray, k: int) -> np.ndarray:
    """Move every row of ``b [J, S]`` by k cells; mass pushed past a wall stays at the wall."""
    S = b.shape[1]
    if k == 0:
        return b.copy()
    out = np.zeros_like(b)
    if abs(k) >= S:
        out[:, -1 if k > 0 else 0] = b.sum(1)
        return out
    if k > 0:
        out[:, k:] = b[:, : S - k]
        out[:, -1] += b[:, S - k :].sum(1)
    else:
        out[:, : S + k] = b[:, -k:]
        out[:, 0] += b[:, :-k].sum(1)
    return out


def sensor_likelihood(n_cells: int, sensor_std: float) -> np.ndarray:
    """``L[z, s] = P(z | s)``: discretised Gaussian around s, normalised over z (σ ≤ 0: exact)."""
    cells = np.arange(n_cells)
    if sensor_std <= 0:
        return np.eye(n_cells)
    L = np.exp(-((cells[:, None] - cells[None, :]) ** 2) / (2.0 * sensor_std**2))
    return L / L.sum(0, keepdims=True)


class ToyBeliefFilter:
    """Predict-update filter of b_t(s, θ); ``joint`` is ``[S, J]`` (s first, θ second)."""

    def __init__(
        self,
        n_cells: int,
        etas: Sequence[float],
        delays: Sequence[int],
        nominal_eta: float,
        onset: int,
        p_slip: float,
        sensor_std: float,
        init_cells: Sequence[int],
        max_speed: float,
        theta_prior: np.ndarray | None = None,
    ):
        self.n_cells, self.onset, self.p_slip = int(n_cells), int(onset), float(p_slip)
        # θ grid: every (η, d) pair, η-major
        self.thetas = np.array([(e, d) for e in etas for d in delays], dtype=np.float64)
        J = len(self.thetas)
        self.nominal_index = int(
            np.flatnonzero((np.isclose(self.thetas[:, 0], nominal_eta)) & (self.thetas[:, 1] == 0))[
                0
            ]
        )
        self.nominal_eta = float(nominal_eta)
        self.prior = (
            np.full(J, 1.0 / J)
            if theta_prior is None
            else np.asarray(theta_prior, float) / np.sum(theta_prior)
        )
        self.offsets = displacement_offsets(max_speed, max(max(etas), nominal_eta))
        self.L = sensor_likelihood(self.n_cells, sensor_std)
        self.init_cells = np.asarray(init_cells, dtype=int)
        self.b = np.zeros((J, self.n_cells))
        self.t = 0
        self.actions: list = []

    @property
    def joint(self) -> np.ndarray:
        return self.b.T

    def theta_index(self, eta: float, delay: int) -> int:
        return int(
            np.flatnonzero(np.isclose(self.thetas[:, 0], eta) & (self.thetas[:, 1] == delay))[0]
        )

    def reset(self, reading: int | None) -> np.ndarray:
        """Prior at t = 0 (uniform over the initial cells, θ nominal), then the first reading."""
        self.b[:] = 0.0
        self.b[self.nominal_index, self.init_cells] = 1.0 / len(self.init_cells)
        self.t, self.actions = 0, []
        self.update(reading)
        return self.joint

    def predict(self, command: float) -> None:
        """Push b through the dynamics of step index t with commanded velocity ``command``."""
        if self.t == self.onset:  # the fault (if any) happens now: θ redrawn from the prior
            self.b = self.prior[:, None] * self.b.sum(0, keepdims=True)
        self.actions.append(float(command))
        active = self.t >= self.onset
        delays = self.thetas[:, 1].astype(int) if active else np.zeros(len(self.thetas), dtype=int)
        etas = self.thetas[:, 0] if active else np.full(len(self.thetas), self.nominal_eta)
        src = self.t - delays
        u = np.where(src >= 0, np.asarray(self.actions)[np.maximum(src, 0)], 0.0)
        pmf = displacement_pmf(etas * u, self.p_slip, self.offsets)
        new = np.zeros_like(self.b)
        for col, k in enumerate(self.offsets):
            w = pmf[:, col]
            if w.any():
                new += w[:, None] * shift_with_walls(self.b, int(k))
        self.b = new
        self.t += 1

    def update(self, reading: int | None) -> None:
        """Bayes update with a reading (None = dropped: no information, no update)."""
        if reading is None:
            return
        post = self.b * self.L[int(reading)][None, :]
        total = post.sum()
        if total > 0:  # a zero-likelihood reading would mean a model mismatch; keep the prior then
            self.b = post / total

    def step(self, command: float, reading: int | None) -> np.ndarray:
        self.predict(command)
        self.update(reading)
        return self.joint


def truth_nll(joint: np.ndarray, theta_index: int) -> float:
    """Epistemic gap of the exact belief (#10): −log b_t(θ_true), the KL divergence from the
    point mass at the true θ to the belief's θ-marginal (``joint`` is ``[S, Θ]``). 0 = the
    belief is certain of the truth; log |Θ| = uniform over the grid."""
    p = float(np.asarray(joint).sum(0)[int(theta_index)])
    return float(-np.log(max(p, 1e-300)))
