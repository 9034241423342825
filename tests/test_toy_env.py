"""Toy robot with exact belief: exact MI, the joint filter, gymnasium conformance, and the App. B
threshold calibration on synthetic κ samples."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from epistrap.envs.toy_belief import displacement_offsets, displacement_pmf, shift_with_walls
from epistrap.envs.toy_robot import ToyRobotEnv
from epistrap.kappa import (
    calibrate_thresholds,
    entropies,
    grid_above,
    mutual_information,
    post_onset_table,
)
from epistrap.utils import EpistrapError


# ------------------------------------------------------------------------ exact MI
def brute_force_mi(p):
    p = p / p.sum()
    ps, pt = p.sum(1), p.sum(0)
    return sum(
        p[i, j] * np.log(p[i, j] / (ps[i] * pt[j]))
        for i in range(p.shape[0])
        for j in range(p.shape[1])
        if p[i, j] > 0
    )


def test_exact_mi_equals_brute_force_on_tiny_grid():
    rng = np.random.default_rng(0)
    p = rng.random((4, 3))
    p[0, 1] = p[2, 2] = 0.0  # zeros must be harmless
    assert mutual_information(p) == pytest.approx(brute_force_mi(p), abs=1e-12)
    batch = np.stack([p, rng.random((4, 3))])
    np.testing.assert_allclose(
        mutual_information(batch), [brute_force_mi(b) for b in batch], atol=1e-12
    )


def test_mi_zero_for_product_and_log_n_for_perfect_coupling():
    ps, pt = np.array([0.1, 0.6, 0.3, 0.0]), np.array([0.25, 0.75])
    assert mutual_information(np.outer(ps, pt)) == pytest.approx(0.0, abs=1e-12)
    assert mutual_information(np.eye(3)) == pytest.approx(np.log(3))
    e = entropies(np.eye(3) / 3)
    assert e["H_s"] + e["H_theta"] - e["H_joint"] == pytest.approx(e["I"])
    with pytest.raises(EpistrapError):
        mutual_information(-np.eye(2))


# -------------------------------------------------------------------------- filter
def test_transition_pieces():
    offs = displacement_offsets(2, 1.0)
    pmf = displacement_pmf(np.array([0.75, -2.0, 0.0]), 0.1, offs)
    np.testing.assert_allclose(pmf.sum(1), 1.0)
    np.testing.assert_allclose(pmf @ offs, [0.75, -2.0, 0.0])  # mean displacement = η·u
    b = np.array([[0.5, 0.25, 0.25, 0.0]])
    np.testing.assert_allclose(shift_with_walls(b, 2), [[0, 0, 0.5, 0.5]])
    np.testing.assert_allclose(shift_with_walls(b, -1), [[0.75, 0.25, 0, 0]])


def rollout(env, filt, steps, seed):
    obs, info = env.reset(seed=seed)
    joint = filt.reset(info["reading"])
    out = [(joint, info)]
    for t in range(steps):
        a = 3 if (t // 6) % 2 == 0 else 1  # commands +1 / −1
        obs, _, _, trunc, info = env.step(a)
        out.append((filt.step(env.command(a), info["reading"]), info))
    return out


def test_filter_posterior_normalised_and_never_rules_out_the_truth():
    env = ToyRobotEnv(n_cells=21, onset=10, shift=0.5, delay=2, p_drop=0.5, sensor_std=0.8)
    filt = env.make_filter()
    for joint, info in rollout(env, filt, 60, seed=1):
        assert joint.sum() == pytest.approx(1.0) and np.all(joint >= 0)
        priv = info["privileged"]
        # info's θ is the one in force from now on (stressors.py); the step just taken used the
        # nominal θ when it was the last pre-onset step
        j = (
            filt.nominal_index
            if priv["t"] == env.onset
            else filt.theta_index(priv["theta"]["eta"], priv["theta"]["action_delay"])
        )
        assert joint[priv["state"], j] > 0  # the env and the filter share one model
    assert mutual_information(joint) >= 0


def test_filter_identifies_theta_with_good_sensor_and_mi_zero_before_onset():
    env = ToyRobotEnv(
        n_cells=41, onset=10, shift=0.5, delay=1, p_drop=0.0, sensor_std=0.5, p_slip=0.05
    )
    filt = env.make_filter()
    trace = rollout(env, filt, 120, seed=0)
    assert all(mutual_information(j) == pytest.approx(0.0, abs=1e-12) for j, _ in trace[:10])
    joint = trace[-1][0]
    assert joint.sum(0)[filt.theta_index(0.5, 1)] > 0.9


@pytest.mark.parametrize("continuous", [False, True])
def test_gymnasium_env_checker_passes(continuous):
    check_env(
        ToyRobotEnv(continuous=continuous, p_drop=0.3, delay=1, shift=0.25, onset=3),
        skip_render_check=True,
    )


def test_bad_toy_parameters_raise():
    with pytest.raises(EpistrapError, match="shift=0.3"):
        ToyRobotEnv(shift=0.3)
    with pytest.raises(EpistrapError, match="delay"):
        ToyRobotEnv(delay=5)


# --------------------------------------------------------------------- calibration
def test_grid_above_is_strict():
    assert grid_above(0.1425, 0.05) == 0.15
    assert grid_above(0.15, 0.05) == 0.2  # a quantile on the grid moves up one step
    assert grid_above(0.0, 0.05) == 0.05


def test_calibration_on_synthetic_kappa():
    rng = np.random.default_rng(0)
    samples = {
        "C1": rng.uniform(0.0, 0.15, 20000),  # q95 ≈ 0.1425 -> τ_low = 0.15
        "C2": rng.uniform(0.05, 0.13, 20000),  # mean 0.09
        "C3": rng.normal(0.332, 0.05, 20000),  # most demanding single, q95 ≈ 0.414 -> τ_high = 0.45
        "C4": rng.normal(0.496, 0.1, 20000),
    }
    cal = calibrate_thresholds(samples)
    assert cal["tau_low"] == 0.15 and cal["tau_high"] == 0.45
    assert cal["details"]["most_demanding_single"] == "C3"
    # the paper's case: C1's q95 ≈ 0.15 -> τ_low = 0.2; a mild single stressor floors τ_high at
    # τ_low + grid
    paper = {"C1": rng.uniform(0.0, 0.16, 20000), "C2": rng.uniform(0.0, 0.1, 20000)}
    cal = calibrate_thresholds(paper, singles=("C2", "C3"))
    assert cal["tau_low"] == 0.2 and cal["tau_high"] == 0.25 and cal["details"]["tau_high_floored"]
    table = post_onset_table(samples, 0.2, 0.5).set_index("condition")
    assert list(table["regime"]) == ["low", "low", "transition", "transition"]
    assert table.loc["C3", "kappa_mean"] == pytest.approx(0.332, abs=0.01)
    with pytest.raises(EpistrapError, match="'C1'"):
        calibrate_thresholds({"C2": samples["C2"]})
