"""Dynamics Information-Seeking on θ (issue #21, item 2; paper Sec. 3, π_DIS = argmax_a
I(θ; o_{t+1} | b_t, a)): ``regime=adaptive_theta``.

- **Trigger** (``dis_trigger=belief``): the belief is unsure which dynamics kind is in force,
  1 − max_k q_t(kind) > ``dis_uncertainty``; DIS stops by itself once the belief has identified
  the kind. (``dis_trigger=kappa`` keeps the κ regime of the previous step as the trigger.)
- **Score** (``dis_score=theta``): for the policy's action and K − 1 Gaussian perturbations of it
  (std ``dis_noise / 2``, Transition's), the BALD-style information about θ of o_{t+1}
  (:func:`epistrap.belief.predictive.expected_information`) over ``dis_theta_samples`` θ drawn
  from the belief's posterior, with the θ-conditioned model and the agent's own recent actions;
  the best candidate is executed at full scale; with ``dis_min_gain`` > 0 only where its
  information exceeds the policy's own action's by that many nats (the second design). Nothing
  here reads the simulator or the privileged channel.
- **Pairing**: each env row draws its candidates and θ samples from its own generator, seeded
  with its episode seed (:class:`RowGenerators`), and only at the steps where DIS is on for it,
  so a row's episode does not depend on what the job's other rows do: C1's episodes are the
  same in every configuration of a sweep, as without DIS.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from epistrap.regime.selector import LOW, TRANSITION
from epistrap.utils import EpistrapError

DIS_SCORES = ("ensemble", "theta")
DIS_TRIGGERS = ("kappa", "belief")


def resolve_theta_model(value: str) -> Path:
    """``regime.theta_model``: a shipped belief's name (its ``theta_model.pt``) or a file."""
    from epistrap.belief.api import BELIEFS, belief_dir

    path = belief_dir(value) / "theta_model.pt" if value in BELIEFS else Path(value).expanduser()
    if not path.is_file():
        raise EpistrapError(
            f"regime.theta_model={value!r}: no θ model there (a shipped belief: "
            f"{', '.join(BELIEFS)}, or a theta_model.pt from benchmarks/belief/theta_model.py)"
        )
    return path


def validate_dis(regime_cfg, has_belief: bool) -> None:
    score = str(regime_cfg.get("dis_score", "ensemble"))
    trigger = str(regime_cfg.get("dis_trigger", "kappa"))
    if score not in DIS_SCORES:
        raise EpistrapError(f"regime.dis_score={score!r}: expected one of {', '.join(DIS_SCORES)}")
    if trigger not in DIS_TRIGGERS:
        raise EpistrapError(
            f"regime.dis_trigger={trigger!r}: expected one of {', '.join(DIS_TRIGGERS)}"
        )
    gain = float(regime_cfg.get("dis_min_gain", 0.0))
    if not gain >= 0.0:
        raise EpistrapError(f"regime.dis_min_gain={gain}: must be >= 0 (nats; 0 = always act)")
    if (score == "theta" or trigger == "belief") and not has_belief:
        raise EpistrapError(
            f"regime.dis_score={score} / dis_trigger={trigger} read the belief over θ: "
            "add belief=walker2d"
        )


def belief_unsure(post, u_on: float) -> np.ndarray:
    """``[N]`` bool: the belief is unsure of the dynamics kind, 1 − max_k q_t(kind) > u_on."""
    return 1.0 - post.p_kind.max(1) > float(u_on)


class RowGenerators:
    """One numpy generator per env row, seeded with the row's seed: ``random(shape)`` and
    ``standard_normal(shape)`` (``shape[0]`` = rows) draw for the rows in :attr:`active` only,
    each from its own generator (the others get zeros and do not advance), so a row's draws
    depend on its seed and its own history, never on the other rows of the batch."""

    def __init__(self, seeds, tag: int):
        self.gens = [np.random.default_rng([int(s), int(tag)]) for s in seeds]
        self.active = np.ones(len(self.gens), dtype=bool)

    def _draw(self, method: str, shape: tuple) -> np.ndarray:
        out = np.zeros(shape)
        for i in np.flatnonzero(self.active):
            out[i] = getattr(self.gens[i], method)(shape[1:])
        return out

    def random(self, shape: tuple) -> np.ndarray:
        return self._draw("random", shape)

    def standard_normal(self, shape: tuple) -> np.ndarray:
        return self._draw("standard_normal", shape)


class DISTheta:
    """``choose(obs, act, post, regime_prev, stepped) -> (executed actions, dis flags)``;
    ``seeds``: each env row's episode seed (its own generator: :class:`RowGenerators`)."""

    def __init__(self, regime_cfg, low, high, seed: int, max_delay: int, act_dim: int, *, seeds):
        from epistrap.belief.predictive import ActionHistory, load
        from epistrap.regime.adaptive import DISController

        self.cfg = regime_cfg
        self.model = load(resolve_theta_model(str(regime_cfg.theta_model)))
        self.controller = DISController(regime_cfg, low, high, seed=int(seed))
        self.rows = RowGenerators(seeds, 0xD15)
        self.m, self.max_delay = int(regime_cfg.dis_theta_samples), int(max_delay)
        self.u_on = float(regime_cfg.dis_uncertainty)
        self.min_gain = float(regime_cfg.dis_min_gain)
        self.history = ActionHistory(len(seeds), act_dim)

    def triggered(self, post, regime_prev, stepped) -> np.ndarray:
        if str(self.cfg.dis_trigger) == "belief":
            return stepped & belief_unsure(post, self.u_on)
        return stepped & (np.asarray(regime_prev) != LOW)

    def choose(self, obs, act, post, regime_prev, stepped):
        from epistrap.belief.predictive import expected_information, sample_theta

        act = np.asarray(act, dtype=np.float64)
        on = self.triggered(post, regime_prev, stepped)
        out = act.copy()
        if on.any() and self.controller.k > 1:
            self.rows.active = on  # only these rows draw, each from its own generator
            k, (n, a) = self.controller.k, act.shape
            eps = self.rows.standard_normal((n, k - 1, a)).transpose(1, 0, 2)
            cand = self.controller.candidates(act, np.where(on, TRANSITION, LOW), eps=eps)
            theta = sample_theta(post, self.m, self.rows, dense=True)
            visible = 1.0 - post.p_hidden
            ig = np.stack([
                expected_information(self.model, obs, self.history.lags(c), theta, visible,
                                     self.max_delay)
                for c in cand
            ])  # fmt: skip
            best = cand[np.argmax(ig, 0), np.arange(len(act))]
            if self.min_gain > 0:  # worth it only where probing reveals more than acting does
                on = on & (ig.max(0) - ig[0] > self.min_gain)
            out[on] = best[on]
        self.history.record(out)
        return out.astype(np.float32), on
