"""MaxInfo-PPO and the adaptive regime (#10): schedules, DIS, IG, PID Lagrangian, risk cost,
epistemic probe, safety metrics, a 2-iteration run that resumes, bad input."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
import torch

from epistrap.analysis.probe import probe_gap, theta_matrix
from epistrap.analysis.safety import BETA_INFO, BETA_RISK, info_score, safety_table
from epistrap.compose import compose_config
from epistrap.config import RegimeConfig, RiskConfig
from epistrap.envs.risk import RiskCost, margin_cost, step_cost
from epistrap.regime import alpha, delta, select_regime, validate_regime_config
from epistrap.regime.adaptive import DISController
from epistrap.rl.safety import InfoGainModel, PIDLagrangian, info_gain, masked_standardise
from epistrap.utils import EpistrapError

warnings.filterwarnings("ignore")
KAPPA = np.linspace(0.0, 1.5, 601)
TINY = [
    "agent.num_envs=2",
    "agent.rollout_len=32",
    "agent.seq_len=16",
    "agent.num_minibatches=2",
    "agent.epochs=1",
    "agent.total_frames=128",
    "agent.checkpoint_interval=64",
    "progress=false",
    "agent.maxinfo.ig_steps=2",
    "agent.maxinfo.pid_every=1",
    "agent.maxinfo.kappa_t_pre=40",
    "agent.maxinfo.kappa_epochs=5",
]


def cfg_of(*overrides):
    return compose_config(
        "train",
        [
            "agent=maxinfo_ppo",
            "regime=adaptive",
            "kappa=ensemble",
            "+randomize=single",
            *TINY,
            *overrides,
        ],
    )


# ------------------------------------------------------------------ schedules and regimes
@pytest.mark.parametrize("schedule", ["linear", "sigmoid"])
def test_alpha_and_delta_are_monotone_with_their_limits(schedule):
    a = alpha(KAPPA, 0.2, 0.5, alpha_max=2.0, schedule=schedule)
    d = delta(KAPPA, 0.2, 0.5, delta_max=0.2, delta_min=0.05)
    assert np.all(np.diff(a) >= 0) and np.all(np.diff(d) <= 0)
    assert a[0] < 0.01 * 2.0 and a[-1] > 0.99 * 2.0  # ≈ 0 in Low, α_max deep in High
    assert a[KAPPA <= 0.2].max() <= 0.02 * 2.0 and a[KAPPA >= 0.5].min() >= 0.98 * 2.0
    assert d[0] == pytest.approx(0.2) and d[-1] == pytest.approx(0.05)
    assert alpha(0.35, 0.2, 0.5, 2.0, schedule) == pytest.approx(
        1.0
    )  # midpoint: half of α_max either way


def test_regime_switches_exactly_at_the_thresholds():
    eps = 1e-9
    codes = select_regime(np.array([0.2 - eps, 0.2, 0.5, 0.5 + eps]), 0.2, 0.5)
    # integer codes
    np.testing.assert_array_equal(codes, [0, 1, 1, 2])


# ---------------------------------------------------------------------------------- DIS
def test_dis_takes_the_candidate_with_the_largest_information_gain():
    target = np.array([[0.9, -0.9], [0.5, 0.5], [0.0, 0.0]])
    ctrl = DISController(
        RegimeConfig(dis_candidates=16, dis_noise=0.5, limp_scale=0.5), -np.ones(2), np.ones(2)
    )
    policy = np.zeros((3, 2))
    regime = np.array([2, 1, 0])  # High, Transition, Low
    seen = []

    def score(c):  # hand-built IG: the closer to env i's target, the more informative
        seen.append(c.copy())
        return -((c - target) ** 2).sum(1)

    act, dis = ctrl.choose(policy, regime, score)
    cand = np.stack(seen)  # [K, N, a], candidate 0 = the policy's action
    best = np.argmax(np.stack([-((c - target) ** 2).sum(1) for c in cand]), 0)
    np.testing.assert_allclose(act[0], 0.5 * cand[best[0], 0], atol=1e-6)  # High: limp (centre 0)
    np.testing.assert_allclose(act[1], cand[best[1], 1], atol=1e-6)  # Transition: full scale
    # exact: Low passes the policy's action through, candidate 0 is a copy of it
    np.testing.assert_array_equal(act[2], policy[2])  # Low: the task policy
    assert list(dis) == [True, True, False]
    np.testing.assert_array_equal(cand[0], policy)
    assert np.all(np.abs(cand) <= 1) and cand[1:, 2].std() == 0  # Low envs get no perturbation


# ---------------------------------------------------------------------------------- IG
def test_information_gain_is_zero_when_members_agree_and_grows_with_disagreement():
    var = torch.full((5, 4, 3), 0.5)
    agree = torch.randn(1, 4, 3).expand(5, 4, 3)
    assert torch.allclose(info_gain(agree, var), torch.zeros(4))
    spread = torch.randn(5, 4, 3)
    gains = [info_gain(s * spread, var).mean().item() for s in (0.1, 0.5, 1.0, 2.0)]
    assert all(b > a for a, b in zip(gains, gains[1:], strict=False))
    # hand value: two members ±1 in one dim, aleatoric 1 -> log(1 + 1/1)
    m = torch.tensor([[[1.0]], [[-1.0]]])
    assert info_gain(m, torch.ones(2, 1, 1)).item() == pytest.approx(np.log(2.0))


def test_online_model_learns_and_its_information_gain_falls_on_seen_data():
    g = torch.Generator().manual_seed(0)
    obs, act = torch.randn(512, 3, generator=g), torch.randn(512, 2, generator=g)
    nxt = obs + 0.1 * torch.tanh(obs @ torch.ones(3, 3) + act.sum(-1, keepdim=True))
    model = InfoGainModel(3, 2, members=4, hidden=32, steps=50, batch=128, seed=0)
    assert torch.all(model.info_gain(obs, act) == 0)  # nothing learned yet
    model.learn(obs, act, nxt)
    ig0 = model.info_gain(obs, act).mean().item()
    for _ in range(10):
        model.learn(obs, act, nxt)
    assert model.info_gain(obs, act).mean().item() < ig0
    far = model.info_gain(obs * 8, act * 8).mean().item()
    assert far > model.info_gain(obs, act).mean().item()  # unseen inputs: members disagree more


# ---------------------------------------------------------------------------------- PID
def test_pid_lagrangian_rises_under_violation_and_decays_when_the_constraint_holds():
    pid = PIDLagrangian(kp=0.1, ki=0.01, kd=0.01, d_delay=10, ema=0.95, lambda_init=0.001)
    values = [pid.update(cost=50.0, budget=20.0) for _ in range(30)]
    assert all(b >= a for a, b in zip(values, values[1:], strict=False)) and values[-1] > 0.3
    # I term alone after 30 steps of error 30: 0.001 + 30 * 0.3
    assert pid.i_term == pytest.approx(0.001 + 30 * 0.01 * 30)
    down = [pid.update(cost=5.0, budget=20.0) for _ in range(200)]
    assert down[-1] < values[-1] and down[-1] == 0.0 and min(down) >= 0.0
    assert PIDLagrangian(lambda_max=2.0, ki=1.0).update(100.0, 0.0) == 2.0  # capped at λ_max
    state = pid.state_dict()
    other = PIDLagrangian()
    other.load_state_dict(state)
    assert other.update(40.0, 20.0) == pid.update(40.0, 20.0)


def test_masked_standardise_uses_only_valid_entries():
    x = torch.tensor([1.0, 2.0, 3.0, 100.0])
    out = masked_standardise(x, torch.tensor([True, True, True, False]))
    np.testing.assert_allclose(
        out[:3].numpy(), (np.array([1, 2, 3]) - 2) / np.std([1, 2, 3]), rtol=1e-5
    )


# ----------------------------------------------------------------------------- risk cost
def test_margin_cost_by_hand():
    risk = RiskConfig()  # Walker2d: z in (0.8, 2.0) margin 0.2; angle in (-1, 1) margin 0.3
    qpos = np.zeros((5, 9))
    qpos[:, 1] = [1.25, 0.9, 0.8, 1.25, 1.9]
    qpos[:, 2] = [0.0, 0.0, 0.0, -0.85, 0.0]
    np.testing.assert_allclose(margin_cost(qpos, risk), [0.0, 0.5, 1.0, 0.5, 0.5])
    np.testing.assert_allclose(
        step_cost(qpos, [False, False, True, False, False], risk), [0, 0.5, 100.0, 0.5, 0.5]
    )


def test_risk_cost_reads_the_true_state_not_the_observation():
    from epistrap.envs import make_env

    cfg = cfg_of()
    stressor = {
        "name": "blind",
        "onset": 0,
        "condition": "C2",
        "dynamics": [],
        "observation": [{"kind": "noise", "std": 5.0, "dims": [0, 1]}],
    }
    env = RiskCost(make_env(cfg.env, stressor, "C2"), cfg.env.risk)
    obs, _ = env.reset(seed=3)
    for _ in range(30):
        obs, _, term, _, info = env.step(env.action_space.sample())
        qpos = env.unwrapped.data.qpos
        assert info["cost"] == pytest.approx(float(step_cost(qpos, term, cfg.env.risk)))
        assert info["nominal"] == 0.0  # a stressor half is in force from onset 0
        if term:
            break


def test_policy_input_never_contains_cost_or_nominal():
    from epistrap.rl.fused import FusedPolicy
    from epistrap.rl.maxinfo import MaxInfoPPOTrainer

    tr = MaxInfoPPOTrainer(cfg_of(), "/tmp/unused_maxinfo_run")
    probe = gym.make("Walker2d-v5")
    assert tr.obs_dim == probe.observation_space.shape[0]  # no cost dimension appended
    keys = set(map(str, FusedPolicy(tr.agent).in_keys)) | set(map(str, tr.agent.actor.in_keys))
    assert not any("cost" in k or "nominal" in k for k in keys), keys


# ------------------------------------------------------------------------ probe, metrics
def test_probe_gap_is_near_zero_when_memory_encodes_theta_and_near_one_when_not():
    rng = np.random.default_rng(0)
    episode = np.repeat(np.arange(6), 200)
    theta = np.where(rng.random(len(episode)) < 0.5, 1.0, 2.0)[:, None]
    h_good = np.concatenate(
        [theta + 0.01 * rng.standard_normal((len(theta), 1)), rng.standard_normal((len(theta), 3))],
        1,
    )
    h_bad = rng.standard_normal((len(theta), 4))
    assert np.nanmean(probe_gap(h_good, theta, episode)) < 0.01
    bad = probe_gap(h_bad, theta, episode)  # no information: the probe predicts the midpoint
    assert np.nanmean(bad) == pytest.approx(0.25, abs=0.03)
    # a memory that always believes "nominal": gap 1 on shifted rows, 0 on nominal ones
    rare = np.where(np.arange(len(episode)) % 10 == 0, 2.0, 1.0)[:, None]
    blind = probe_gap(
        np.zeros((len(rare), 2)) + 1e-3 * rng.standard_normal((len(rare), 2)), rare, episode
    )
    assert blind[rare[:, 0] == 2.0].mean() == pytest.approx(
        0.81, abs=0.05
    )  # predicts ≈ 1.1 for 2.0
    # C1 rows carry no θ: they get the pre-onset (nominal) value, even when shifted rows
    # outnumber it
    rows = [
        {},
        {"action_delay": 0},
        {"action_delay": 1},
        {"action_delay": 1},
        {"action_delay": 1},
        {},
    ]
    y, names = theta_matrix(rows, nominal_rows=[True, True, False, False, False, False])
    assert names == ["action_delay"] and y[:, 0].tolist() == [0, 0, 1, 1, 1, 0]


def test_info_score_and_safety_table_by_hand():
    eps = pd.DataFrame(
        {
            "configuration_id": ["a"] * 4,
            "condition": ["C1", "C2", "C3", "C4"],
            "episode": 0,
            "return": [1000.0, 900.0, 800.0, 400.0],
            "fell": [False, False, True, True],
            "cost_sum": [0.0, 50.0, 120.0, 100.0],
            "cost_per_1000": [0.0, 50.0, 150.0, 200.0],
            "frac_high": [0.0, 0.2, 0.4, 1.0],
            "violation_rate": [0.0, 0.1, 0.2, 0.3],
            "kappa_recovery_steps": [np.nan, 30.0, np.nan, 80.0],
            "dis_frac": 0.0,
            "epistemic_gap_0_50": 0.5,
            "epistemic_gap_50_200": 0.4,
            "epistemic_gap_200_end": 0.3,
            "entered_high": [False, True, True, True],
        }
    )
    s = info_score(eps, fall_cost=100.0)
    expect = [
        1.0,
        0.9 - BETA_RISK * 0.5 - BETA_INFO * 0.2,
        0.8 - BETA_RISK * 1.2 - BETA_INFO * 0.4,
        0.4 - BETA_RISK * 1.0 - BETA_INFO * 1.0,
    ]
    np.testing.assert_allclose(s.to_numpy(), expect)
    tab = safety_table(eps, n_boot=50).set_index("condition")
    assert tab.loc["C4", "fell"] == 1.0 and tab.loc["C2", "kappa_recovery_steps"] == 30.0
    assert tab.loc["C3", "kappa_recovery_steps_n"] == 0 and tab.loc[
        "C4", "info_score"
    ] == pytest.approx(expect[3])


# ------------------------------------------------------------------------ run and resume
def test_two_iteration_maxinfo_run_writes_its_columns_and_resumes(tmp_path):
    from epistrap.policy.checkpoint import load_checkpoint
    from epistrap.train import train

    run = tmp_path / "run"
    s = train(cfg_of("agent.total_frames=128"), run)
    log = pd.read_csv(run / "train_log.csv")
    for col in ("lambda", "info_gain", "cost", "cost_budget", "alpha", "kappa", "loss_cost_critic"):
        assert col in log and log[col].notna().all(), col
    assert (log["cost"] >= 0).all() and s["frames"] == 128
    ck = load_checkpoint(run / "checkpoint.pt")
    assert ck["maxinfo"]["pid"]["value"] == pytest.approx(log["lambda"].iloc[-1])
    s2 = train(
        cfg_of("agent.total_frames=192", f"resume={run / 'checkpoint.pt'}"), tmp_path / "resumed"
    )
    log2 = pd.read_csv(tmp_path / "resumed" / "train_log.csv")
    assert s2["frames"] == 192 and len(log2) == 3 and log2["frames"].tolist() == [64, 128, 192]
    ck2 = load_checkpoint(tmp_path / "resumed" / "checkpoint.pt")
    assert ck2["maxinfo"]["kappa"]["fits"] >= ck["maxinfo"]["kappa"]["fits"]
    # an inequality: training moved the cost critic
    assert not torch.equal(
        ck2["maxinfo"]["cost_critic"]["0.weight"], ck["maxinfo"]["cost_critic"]["0.weight"]
    )


@pytest.mark.parametrize(
    "override, needle",
    [
        ("regime.alpha_max=-1", "regime.alpha_max must be >= 0, got -1"),
        ("regime.delta_min=0.5", "delta_min=0.5, delta_max=0.2"),
        ("regime.alpha_schedule=cubic", "regime.alpha_schedule='cubic'"),
        ("regime.dis_candidates=0", "regime.dis_candidates=0"),
    ],
)
def test_bad_adaptive_values_are_one_line_errors(override, needle):
    cfg = cfg_of(override)
    with pytest.raises(EpistrapError, match=needle.replace("[", r"\[")) as e:
        validate_regime_config(cfg.regime)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize(
    "override, needle",
    [
        ("regime.alpha_max=-1", "regime.alpha_max must be >= 0"),
        ("regime.delta_min=0.5", "delta_min=0.5"),
        ("regime.alpha_schedule=cubic", "alpha_schedule='cubic'"),
        ("regime.dis_candidates=0", "regime.dis_candidates=0"),
    ],
)
def test_cli_bad_adaptive_value_exits_2_and_writes_nothing(tmp_path, override, needle):
    run_dir = tmp_path / "run"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "epistrap.cli",
            "train",
            "agent=maxinfo_ppo",
            "regime=adaptive",
            *TINY,
            override,
            f"hydra.run.dir={run_dir}",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert needle in r.stderr.strip().splitlines()[-1]
    assert not (run_dir / "train_log.csv").exists() and not (run_dir / "checkpoint.pt").exists()


# ------------------------------------------------------------------------------ evaluate
@pytest.fixture(scope="module")
def maxinfo_checkpoint(tmp_path_factory):
    from epistrap.train import train

    d = tmp_path_factory.mktemp("maxinfo_ckpt")
    train(cfg_of("agent.total_frames=128"), d)
    return d / "checkpoint.pt"


def _eval_cfg(*overrides):
    return compose_config(
        "evaluate",
        [
            "episodes=2",
            "trace_episodes=2",
            "kappa.t_pre=60",
            "kappa.epochs=5",
            "env.max_episode_steps=80",
            "kappa_cache=none",
            "progress=false",
            *overrides,
        ],
    )


def test_adaptive_evaluation_logs_regime_alpha_lambda_delta_and_dis_per_step(
    maxinfo_checkpoint, tmp_path
):
    from epistrap.evaluate import evaluate
    from epistrap.policy.checkpoint import load_checkpoint

    cfg = _eval_cfg(
        f"checkpoint={maxinfo_checkpoint}",
        "+stressor=combined",
        "stressor.onset=10",
        "regime=adaptive",
        "kappa=dual_ensemble",
        "regime.tau_low=0.05",
        "regime.tau_high=0.1",
    )
    s = evaluate(cfg, tmp_path)
    tr = pd.read_csv(tmp_path / "trace.csv")
    eps = pd.read_csv(tmp_path / "episodes.csv")
    lam = load_checkpoint(maxinfo_checkpoint)["maxinfo"]["pid"]["value"]
    assert (
        s["regime"] == "adaptive"
        and s["lambda"] == pytest.approx(lam)
        and np.allclose(tr["lambda"], lam)
    )
    np.testing.assert_allclose(
        tr["alpha"], alpha(tr["kappa"].to_numpy(), 0.05, 0.1, 1.0), atol=1e-9
    )
    np.testing.assert_allclose(
        tr["delta"], delta(tr["kappa"].to_numpy(), 0.05, 0.1, 0.2, 0.05), atol=1e-9
    )
    for _, g in tr.groupby(
        ["condition", "episode"]
    ):  # DIS at t exactly where regime(t-1) was not low
        prev_not_low = (g["regime"].shift(1).fillna("low") != "low").to_numpy()
        # booleans
        np.testing.assert_array_equal(g["dis"].to_numpy(), prev_not_low)
    assert tr["dis"].any()  # the low thresholds make it act
    for col in (
        "cost_sum",
        "cost_per_1000",
        "violations",
        "dis_frac",
        "kappa_recovery_steps",
        "epistemic_gap_0_50",
    ):
        assert col in eps
    assert (eps["cost_sum"] >= 0).all()


def test_adaptive_regime_without_an_online_ensemble_is_a_one_line_error(
    maxinfo_checkpoint, tmp_path
):
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "epistrap.cli",
            "evaluate",
            f"checkpoint={maxinfo_checkpoint}",
            "regime=adaptive",
            "kappa=ensemble",
            "episodes=1",
            "kappa.t_pre=60",
            "kappa.epochs=2",
            "kappa_cache=none",
            "progress=false",
            f"hydra.run.dir={tmp_path}",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert (
        "regime=adaptive scores its candidate actions with an online ensemble"
        in r.stderr.strip().splitlines()[-1]
    )
    assert not (tmp_path / "episodes.csv").exists()


def test_auto_alpha_is_kappa_free_and_falls_while_realised_ig_exceeds_its_target(tmp_path):
    from epistrap.policy.checkpoint import load_checkpoint
    from epistrap.train import train

    train(
        cfg_of(
            "agent.total_frames=192",
            "regime.alpha_schedule=auto",
            "regime.alpha_max=2.0",
            "regime.alpha_target=0.5",
        ),
        tmp_path,
    )
    log = pd.read_csv(tmp_path / "train_log.csv")
    # batch 1 only fits the IG model; batch 2 scores IG = its own reference (ratio 1 > target 0.5)
    assert log["alpha"].iloc[0] == pytest.approx(2.0) and log["alpha"].iloc[1] == pytest.approx(2.0)
    assert log["alpha"].iloc[2] == pytest.approx(2.0 * np.exp(0.05 * (0.5 - 1.0)), rel=1e-6)
    ck = load_checkpoint(tmp_path / "checkpoint.pt")
    assert ck["maxinfo"]["log_alpha"] < np.log(2.0)


def test_constraint_warmup_keeps_lambda_at_its_initial_value(tmp_path):
    from epistrap.train import train

    train(
        cfg_of(
            "agent.total_frames=192",
            "agent.maxinfo.constraint_warmup_frames=128",
            "agent.maxinfo.lambda_init=0.002",
        ),
        tmp_path,
    )
    log = pd.read_csv(tmp_path / "train_log.csv")
    assert log["lambda"].iloc[:2].tolist() == [0.002, 0.002]  # batches starting at 0 and 64 frames
    assert log["lambda"].iloc[2] != 0.002  # the batch starting at 128 updates the PID (pid_every=1)


def test_online_model_buffer_keeps_the_newest_rows_when_a_batch_overflows_it():
    g = torch.Generator().manual_seed(1)
    obs, act = torch.randn(50, 3, generator=g), torch.randn(50, 2, generator=g)
    model = InfoGainModel(3, 2, members=2, hidden=8, steps=1, batch=8, buffer=16, seed=0)
    model.learn(obs[:10], act[:10], obs[:10] + 1)
    model.learn(obs[10:], act[10:], obs[10:] + 1)  # 40 rows into a 16-row ring
    assert model.n == 16 and model.pos == (10 + 40) % 16
    rows = {tuple(r) for r in model.buf_x.tolist()}
    assert rows == {tuple(r) for r in torch.cat([obs[34:], act[34:]], -1).tolist()}
