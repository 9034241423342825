"""DIS detected from behaviour (epistrap/evaluation/probe.py): the executed action's
information-gain rank among reference actions, split before / after the onset."""

from __future__ import annotations

import warnings
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from epistrap.compose import compose_config
from epistrap.evaluation.metrics import ProbeBehaviour
from epistrap.evaluation.probe import ProbeScorer
from epistrap.evaluation.step import KappaOut, StepData

warnings.filterwarnings("ignore")


class NormGain:
    """A stand-in ensemble whose expected information gain is the action's squared norm."""

    def candidate_info_gain(self, obs, act):
        return (np.asarray(act) ** 2).sum(-1)


def _scorer(noise):
    return ProbeScorer(NormGain(), 16, noise, -np.ones(3), np.ones(3), seed=0)


def test_rank_is_one_for_the_most_informative_action_and_zero_for_the_least():
    obs, stepped = np.zeros((3, 5)), np.array([True, True, False])
    act = np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    rank = _scorer(0.0).rank(obs, act, stepped)  # uniform references over the box
    assert rank[0] == 1.0 and rank[1] == 0.0 and np.isnan(rank[2])
    rank = _scorer(0.3).rank(obs, act, stepped)  # Gaussian ones around the action (clipped:
    assert rank[0] >= 0.5 and rank[1] == 0.0  # a reference clipped to the corner ties at 1/2)
    mid = _scorer(0.0).rank(obs[:1], np.full((1, 3), 0.58), np.ones(1, dtype=bool))
    assert 0.2 < mid[0] < 0.8  # |a|^2 ~ 1 sits mid-way among uniform actions (E|a|^2 = 1)


def _step(t, onset, rank, gain):
    n = len(rank)
    ones, zeros = np.ones(n, dtype=bool), np.zeros(n)
    kap = KappaOut.empty(n)
    kap.info_gain = np.asarray(gain, dtype=float)
    return StepData(
        t=t, onset=onset, stepped=ones, post=ones & (t >= onset), obs=zeros,
        act=np.zeros((n, 1)), next_obs=zeros, reward=zeros, vx=zeros, cost=zeros, kappa=kap,
        regime=zeros.astype(int), alpha=zeros, delta=zeros, dis=np.zeros(n, dtype=bool),
        probe_rank=np.asarray(rank, dtype=float),
    )  # fmt: skip


def test_metric_splits_pre_and_post_onset_and_ignores_nan():
    m = ProbeBehaviour(SimpleNamespace(n=2), onset=2)
    for t, rank, gain in [(0, [0.2, 0.4], [1, 1]), (1, [0.4, np.nan], [3, 3]),
                          (2, [0.9, 0.6], [10, 20]), (3, [0.7, 0.8], [30, 40])]:  # fmt: skip
        m.on_step(_step(t, 2, rank, gain))
    r0, r1 = m.row(0), m.row(1)
    assert abs(r0["probe_rank_pre"] - 0.3) < 1e-12
    assert r1["probe_rank_pre"] == 0.4  # the NaN step does not count
    assert abs(r0["probe_rank_post"] - 0.8) < 1e-12 and abs(r1["probe_rank_post"] - 0.7) < 1e-12
    assert r0["probe_info_gain_pre"] == 2.0 and r1["probe_info_gain_post"] == 30.0


def test_columns_are_filled_with_an_online_ensemble_and_nan_without(tmp_path):
    from epistrap.evaluate import evaluate

    base = ["+stressor=combined", "stressor.onset=10", "episodes=1", "trace_episodes=0",
            "env.max_episode_steps=40", "progress=false", "conditions=[C1,C4]"]  # fmt: skip
    evaluate(compose_config("evaluate", [*base, "kappa=dual_ensemble"]), tmp_path / "dual")
    eps = pd.read_csv(tmp_path / "dual" / "episodes.csv")
    cols = ["probe_rank_pre", "probe_rank_post", "probe_info_gain_pre", "probe_info_gain_post"]
    assert eps[cols].notna().all().all()
    assert ((eps[cols[:2]] >= 0) & (eps[cols[:2]] <= 1)).all().all()
    evaluate(compose_config("evaluate", [*base, "kappa=ensemble"]), tmp_path / "plain")
    assert pd.read_csv(tmp_path / "plain" / "episodes.csv")[cols].isna().all().all()


def test_the_theta_instrument_needs_the_belief_and_fills_the_columns(tmp_path):
    from epistrap.evaluate import evaluate
    from epistrap.utils import EpistrapError

    base = ["+stressor=combined", "stressor.onset=10", "episodes=1", "trace_episodes=0",
            "env.max_episode_steps=40", "progress=false", "conditions=[C1,C4]",
            "kappa=ensemble", "probe_source=theta"]  # fmt: skip
    with pytest.raises(EpistrapError, match="add belief=walker2d"):
        evaluate(compose_config("evaluate", base), tmp_path / "none")
    evaluate(compose_config("evaluate", [*base, "belief=walker2d"]), tmp_path / "theta")
    eps = pd.read_csv(tmp_path / "theta" / "episodes.csv")
    ranks = eps[["probe_rank_pre", "probe_rank_post"]]
    assert ranks.notna().all().all() and ((ranks >= 0) & (ranks <= 1)).all().all()
