"""The evaluation driver and its metric objects (epistrap.evaluation)."""

from __future__ import annotations

import warnings
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_dir

from epistrap.config import register_configs
from epistrap.contracts import EPISODE_COLUMNS, EPISODE_METRICS, EPISODE_WRITTEN
from epistrap.evaluation import METRICS, Metric, StepData, run_conditions
from epistrap.evaluation.metrics import RECOVERY_STEPS, KappaRecovery, RiskCost
from epistrap.evaluation.step import KappaOut
from epistrap.paths import conf_dir

warnings.filterwarnings("ignore")
register_configs()
TINY = ["episodes=2", "trace_episodes=1", "env.max_episode_steps=60", "kappa=none",
        "progress=false", "+stressor=combined", "stressor.onset=10"]  # fmt: skip


def _cfg(overrides=()):
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        return compose(config_name="evaluate", overrides=[*TINY, *overrides])


def _batch(n, length):
    return SimpleNamespace(n=n, jobs=[("C1", e) for e in range(n)], length=np.asarray(length))


def _step(t, n, regime, post=True, cost=None, delta=None):
    ones = np.ones(n, dtype=bool)
    zeros = np.zeros(n)
    return StepData(
        t=t, onset=0, stepped=ones, post=ones & post, obs=zeros, act=np.zeros((n, 1)),
        next_obs=zeros, reward=zeros, vx=zeros, cost=zeros if cost is None else np.asarray(cost),
        kappa=KappaOut.empty(n), regime=np.asarray(regime), alpha=zeros,
        delta=zeros if delta is None else np.asarray(delta), dis=np.zeros(n, dtype=bool),
    )  # fmt: skip


def test_metric_columns_are_the_contract_in_order():
    cols = []
    for m in METRICS:
        inst = m(_batch(1, [1]), 0)
        cols += list(inst.columns)
    assert tuple(cols) == EPISODE_METRICS
    assert set(EPISODE_COLUMNS) <= set(EPISODE_WRITTEN)


def test_episodes_csv_has_exactly_the_written_columns(tmp_path):
    from epistrap.evaluate import evaluate

    evaluate(_cfg(), tmp_path)
    eps = pd.read_csv(tmp_path / "episodes.csv")
    assert tuple(eps.columns) == EPISODE_WRITTEN
    assert len(eps) == 8


def test_kappa_recovery_counts_from_onset_after_ten_calm_steps():
    """High at t=2..4, calm from t=5 on: recovered at t=5 (10 calm steps 5..14), i.e. 5 steps
    after onset 0; an env never in High has no recovery."""
    m = KappaRecovery(_batch(2, [30, 30]), onset=0)
    for t in range(30):
        m.on_step(_step(t, 2, [2 if 2 <= t <= 4 else 0, 0]))
    assert m.row(0) == {"entered_high": True, "kappa_recovery_steps": 5}
    assert m.row(1)["entered_high"] is False and np.isnan(m.row(1)["kappa_recovery_steps"])
    assert RECOVERY_STEPS == 10


def test_kappa_recovery_restarts_the_calm_count_on_a_relapse():
    m = KappaRecovery(_batch(1, [40]), onset=0)
    regimes = [2] + [0] * 9 + [2] + [0] * 29  # 9 calm steps, relapse at t=10, calm from t=11
    for t, r in enumerate(regimes):
        m.on_step(_step(t, 1, [r]))
    assert m.row(0)["kappa_recovery_steps"] == 11


def test_risk_cost_counts_violations_only_after_onset():
    m = RiskCost(_batch(1, [4]), onset=2)
    for t, c in enumerate([5.0, 5.0, 0.5, 2.0]):
        m.on_step(_step(t, 1, [0], post=t >= 2, cost=[c], delta=[1.0]))
    row = m.row(0)
    assert row["cost_sum"] == 12.5 and row["violations"] == 1
    assert row["violation_rate"] == 0.5 and row["cost_per_1000"] == 1000 * 12.5 / 4


class StepCounter(Metric):
    """A user's metric: counts the steps it saw and the privileged θ dicts handed to it."""

    columns = ("steps_seen", "theta_seen")

    def __init__(self, batch, onset):
        super().__init__(batch, onset)
        self.steps, self.theta = np.zeros(self.n, int), np.zeros(self.n, int)

    def on_step(self, s):
        self.steps[s.stepped] += 1
        for i in s.theta:
            self.theta[i] += 1

    def row(self, i):
        return {"steps_seen": int(self.steps[i]), "theta_seen": int(self.theta[i])}


def test_a_new_metric_is_one_class_and_sees_every_step():
    from epistrap.paths import reference_checkpoint
    from epistrap.policy.load import load_policy

    cfg = _cfg()
    actor = load_policy(reference_checkpoint(), 17)
    eps, trace, timing = run_conditions(
        cfg, actor, conditions=["C1", "C4"], episodes=2, tau_low=0.2, tau_high=0.5,
        progress=False, trace_episodes=1, metrics=[*METRICS, StepCounter],
    )  # fmt: skip
    assert list(eps.columns[-2:]) == ["steps_seen", "theta_seen"]
    assert (eps.steps_seen == eps.length).all() and (eps.theta_seen == eps.length).all()
    assert timing["env_steps"] == eps.length.sum()
    assert set(trace.episode) == {0}  # trace_episodes=1


def test_run_conditions_takes_keywords_only():
    with pytest.raises(TypeError):
        run_conditions(_cfg(), None, ["C1"], 1, None, 0, 0.2, 0.5)  # type: ignore[misc]


def test_trainer_hook_gives_lambda_and_alpha_only_for_maxinfo():
    from epistrap.evaluate import trainer_evaluation_info

    plain = {"config": {"agent": {"name": "lstm_ppo"}}, "maxinfo": {"pid": {"value": 3.0}}}
    assert trainer_evaluation_info(plain) == {}  # plain PPO: checkpoint keys are not read
    mi = {"config": {"agent": {"trainer": "maxinfo_ppo"}},
          "maxinfo": {"pid": {"value": 3.0}, "log_alpha": np.log(0.25)}}  # fmt: skip
    info = trainer_evaluation_info(mi)
    assert info["lambda"] == 3.0 and info["alpha_auto"] == pytest.approx(0.25)


def test_fast_probe_equals_one_ridge_fit_per_held_out_episode():
    """The epistemic-gap probe from per-episode sufficient statistics is the direct
    leave-one-episode-out ridge fit, to float rounding (off-centre, correlated features)."""
    from epistrap.analysis.probe import probe_gap, probe_gap_direct

    rng = np.random.default_rng(3)
    episode = rng.integers(0, 5, 900)
    theta = np.stack([rng.choice([1.0, 1.5, 2.0], 900), rng.choice([0.0, 2.0], 900)], 1)
    hidden = 5.0 + rng.normal(size=(900, 6)) @ rng.normal(size=(6, 6))
    hidden[:, 0] += theta[:, 0]
    fast, direct = probe_gap(hidden, theta, episode), probe_gap_direct(hidden, theta, episode)
    np.testing.assert_allclose(fast, direct, rtol=1e-8, atol=1e-10)
    assert np.nanmean(fast) < 0.2  # θ_0 is readable from the hidden state: a real signal
