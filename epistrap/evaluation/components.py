"""Components the evaluation driver calls each step: κ (:class:`KappaTracker`), the regime and
its α(κ) / δ(κ) schedules (:class:`RegimeTracker`), and Dynamics Information-Seeking
(:class:`DISStep`, ``regime=adaptive``)."""

from __future__ import annotations

from functools import partial

import numpy as np
from omegaconf import DictConfig, OmegaConf

from epistrap.evaluation.step import KappaOut
from epistrap.regime import schedules, select_regime
from epistrap.utils import EpistrapError


class KappaTracker:
    """κ over the batch (paper Eq. 3). A frozen estimator streams one copy over all envs (each
    with its own stressor description); one that learns online gets a copy per condition, so
    each adapts to its own dynamics."""

    def __init__(self, estimator, jobs, info_of, obs_dim: int, kappa_cfg=None):
        self.groups: list[tuple] = []  # (env indices, estimator copy, masked dims, delays)
        self.gives_info_gain = False
        get = (lambda k, d: kappa_cfg.get(k, d)) if kappa_cfg is not None else (lambda k, d: d)
        #: kappa.sigma_s=measured / sigma_theta_source=belief: from the belief (#20), not told
        self.measured = get("sigma_s", "told") == "measured"
        self.theta_from_belief = get("sigma_theta_source", "ensemble") == "belief"
        self.c_tau = float(get("c_tau", 0.3))
        self.base = estimator  # what it was built from (lockstep.py fuses trackers of one base)
        if estimator is None:
            return
        conditions = list(dict.fromkeys(c for c, _ in jobs))
        for c in conditions if estimator.has_online_part else [None]:
            idx = np.array([i for i, (cc, _) in enumerate(jobs) if c is None or cc == c])
            est_c = estimator.clone()
            est_c.reset(len(idx))
            masked = np.zeros((len(idx), obs_dim), dtype=bool)
            for row, i in enumerate(idx):
                masked[row, info_of[i]["masked_dims"]] = True
            delays = np.array([info_of[i]["delay_steps"] for i in idx])
            self.groups.append((idx, est_c, masked, delays))
        self.gives_info_gain = bool(estimator.gives_info_gain)

    @property
    def active(self) -> bool:
        return bool(self.groups)

    @property
    def fusable(self) -> bool:
        """One frozen copy over all envs, told σ_s and σ_θ from the ensemble: its step is
        row-wise, so several jobs' trackers of one base may share one call (lockstep.py)."""
        return (len(self.groups) == 1 and not self.base.has_online_part
                and not self.measured and not self.theta_from_belief)  # fmt: skip

    def step(self, t: int, onset: int, obs, act, next_obs, stepped, post=None) -> KappaOut:
        """κ of step t; ``post``: the belief's posterior (kappa.sigma_s=measured and
        sigma_theta_source=belief read it instead of the stressor description)."""
        out = KappaOut.empty(len(obs))
        told = not self.measured or post is None
        for idx, est_c, masked, delays in self.groups:
            if not told:  # what the belief measures: hidden dims, delay, from step 0 on
                masked = post.p_hidden[idx] > 0.5
                delays = measured_inputs(post)["delay_steps"][idx]
            # σ_s from the stressor in force at t; masked dims leave the MSE once o_{t+1} is
            # masked; ended envs feed no transition (the dual ensemble must not learn Δo = 0)
            active = (t >= onset) if told else True
            mask_active = (t + 1 >= onset) if told else True
            o = est_c.step(
                obs[idx], act[idx], next_obs[idx], active & stepped[idx],
                masked_dims=masked, delay_steps=delays, mask_active=mask_active & stepped[idx],
            )  # fmt: skip
            out.sigma_theta[idx], out.sigma_s[idx], out.kappa[idx] = (
                o["sigma_theta"],
                o["sigma_s"],
                o["kappa"],
            )
            out.z_theta[idx] = o["z_theta"]
            if "info_gain" in o:  # estimators with gives_info_gain: online disagreement (Sec. 5.1)
                out.info_gain[idx] = o["info_gain"]
        if post is not None and (self.measured or self.theta_from_belief):
            self._from_belief(out, post, stepped)
        return out

    def _from_belief(self, out: KappaOut, post, stepped) -> None:
        """σ_s (measured |M_t|/d and τ_t, Eq. sigma_s) and/or σ_θ (1 − P(nominal)) from the
        belief; κ = σ_θ + σ_s again."""
        from epistrap.belief.metrics import sigma_theta_from_belief
        from epistrap.kappa.estimator import sigma_s

        if self.measured:
            m = measured_inputs(post)
            s_s = sigma_s(m["po"], m["delay_steps"], self.c_tau)
            out.sigma_s[:] = np.where(stepped, s_s, np.nan)
        if self.theta_from_belief:
            out.sigma_theta[:] = np.where(stepped, sigma_theta_from_belief(post), np.nan)
        out.kappa[:] = out.sigma_theta + out.sigma_s

    def candidate_info_gain(self, obs: np.ndarray, cand: np.ndarray) -> np.ndarray:
        """Expected information of candidate actions ``cand`` [N, act] at ``obs`` (DIS)."""
        out = np.zeros(len(obs))
        for idx, est_c, _, _ in self.groups:
            out[idx] = est_c.candidate_info_gain(obs[idx], cand[idx])
        return out


def measured_inputs(post) -> dict:
    from epistrap.belief.metrics import measured_sigma_s_inputs

    return measured_sigma_s_inputs(post)


class RegimeTracker:
    """Regime of κ (paper Table 1), the α(κ) / δ(κ) schedules, and the previous step's regime
    that ``regime=adaptive`` acts on."""

    def __init__(self, regime_cfg, n: int, tau_low: float, tau_high: float, alpha_auto: float):
        if isinstance(regime_cfg, DictConfig):  # read 4x per step: a plain dict is 20x cheaper
            regime_cfg = OmegaConf.to_container(regime_cfg, resolve=True)
        self.cfg, self.tau_low, self.tau_high, self.alpha_auto = (
            regime_cfg,
            tau_low,
            tau_high,
            alpha_auto,
        )
        self.previous = np.zeros(n, dtype=np.int64)

    def step(self, kappa: np.ndarray, stepped: np.ndarray):
        """(regime codes, α, δ) of this step's κ (NaN κ counts as 0)."""
        kap0 = np.nan_to_num(kappa)
        regime = select_regime(kap0, self.tau_low, self.tau_high)
        self.previous = np.where(stepped, regime, self.previous)
        alpha_t, delta_t = schedules(kap0, self.tau_low, self.tau_high, self.cfg, self.alpha_auto)
        return regime, alpha_t, delta_t


class DISStep:
    """Dynamics Information-Seeking at run time (``regime=adaptive``): outside Low, the
    candidate action with the highest expected information about the dynamics replaces the
    policy's (:class:`epistrap.regime.adaptive.DISController`)."""

    def __init__(self, regime_cfg, kappa: KappaTracker, kappa_name: str, action_space, seed: int):
        from epistrap.regime.adaptive import DISController

        if not kappa.active or not kappa.gives_info_gain:
            raise EpistrapError(
                f"regime=adaptive scores its candidate actions with an online ensemble: "
                f"kappa={kappa_name} has none (give a kappa estimator with info gain, "
                "README: Adaptive agent)"
            )
        self.kappa = kappa
        self.controller = DISController(
            regime_cfg, action_space.low, action_space.high, seed=int(seed)
        )

    def choose(self, obs, act, regime_prev, stepped) -> tuple[np.ndarray, np.ndarray]:
        """(actions to apply, which envs DIS acted on)."""
        score = partial(self.kappa.candidate_info_gain, obs)
        act, dis = self.controller.choose(act, regime_prev, score)
        return act, dis & stepped
