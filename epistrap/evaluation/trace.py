"""trace.csv rows: every step of the traced episodes (the first ``trace_episodes`` of each
condition), columns :data:`epistrap.contracts.TRACE_WRITTEN`."""

from __future__ import annotations

import numpy as np
import pandas as pd

from epistrap.contracts import REGIME_NAMES, TRACE_WRITTEN
from epistrap.evaluation.step import StepData


class TraceRecorder:
    def __init__(self, jobs, trace_episodes: int, kappa_active: bool, lam: float):
        self.jobs, self.lam, self.kappa_active = jobs, lam, kappa_active
        self.traced = np.array([e < trace_episodes for _, e in jobs])
        self.rows: list[dict] = []
        self.extra: list[str] = []  # the belief's summary columns, when one runs

    def on_step(self, s: StepData) -> None:
        k = s.kappa
        cols = {}
        if s.belief is not None:
            from epistrap.belief.metrics import summary_columns

            cols = summary_columns(s.belief)
            self.extra = self.extra or list(cols)
        for i in np.flatnonzero(s.stepped & self.traced):
            c, e = self.jobs[i]
            self.rows.append({
                "condition": c, "episode": e, "t": s.t, "vx": s.vx[i], "reward": s.reward[i],
                "sigma_theta": k.sigma_theta[i], "sigma_s": k.sigma_s[i], "kappa": k.kappa[i],
                "regime": REGIME_NAMES[s.regime[i]] if self.kappa_active else "",
                "onset_active": s.t >= s.onset, "info_gain": k.info_gain[i],
                "z_theta": k.z_theta[i], "cost": s.cost[i], "alpha": s.alpha[i],
                "delta": s.delta[i], "lambda": self.lam, "dis": bool(s.dis[i]),
                **{c: v[i] for c, v in cols.items()},
            })  # fmt: skip

    def frame(self) -> pd.DataFrame:
        return pd.DataFrame(self.rows, columns=[*TRACE_WRITTEN, *self.extra])
