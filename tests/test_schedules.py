"""Stressor schedules (epistrap/envs/schedules.py): the value in force, read step by step from the
privileged channel, follows each schedule's formula; ramp 0 is today's step; drift is paired."""

from __future__ import annotations

import numpy as np
import pytest

from epistrap.compose import compose_config
from epistrap.envs.make import half_names, make_env, validate_stressor
from epistrap.utils import EpistrapError

ONSET, T = 5, 40


def _cfg(dynamics: str, observation: str = "mask1", **schedule):
    over = [f"stressor.dynamics.0.schedule.{k}={v}" for k, v in schedule.items()]
    over += [f"stressor.observation.0.schedule.{k}={v}" for k, v in schedule.items()]
    return compose_config(
        "evaluate",
        ["+stressor=combined", f"+dynamics={dynamics}", f"+observation={observation}"]
        + [f"stressor.onset={ONSET}"]
        + over,
    )


def _rollout(cfg, condition="C4", seed=0, steps=T):
    """privileged dicts of o_1..o_T plus observations, with zero actions."""
    env = make_env(cfg.env, cfg.stressor, condition)
    obs, info = env.reset(seed=seed)
    privs, observations = [], [obs]
    for _ in range(steps):
        obs, _, term, trunc, info = env.step(np.zeros(env.action_space.shape))
        privs.append(info["privileged"])
        observations.append(obs)
        if term or trunc:
            break
    return privs, np.stack(observations)


def _levels_formula(kind, t, **p):
    """λ_t of the dynamics applied at step index t (0-based), from the docstring's formulas."""
    if t < ONSET:
        return 0.0
    if kind == "ramp":
        n = p["ramp_steps"]
        return 1.0 if n == 0 else min(1.0, (t - ONSET + 1) / n)
    if kind == "intermittent":
        return float((t - ONSET) % (p["on_steps"] + p["off_steps"]) < p["on_steps"])
    return 1.0


@pytest.mark.parametrize(
    "kind,params",
    [("ramp", {"ramp_steps": 10}), ("intermittent", {"on_steps": 4, "off_steps": 3})],
)
def test_mass_and_delay_in_force_follow_the_formula(kind, params):
    cfg = _cfg("mass1_5", kind=kind, **params)
    privs, _ = _rollout(cfg)
    model = make_env(cfg.env).unwrapped.model
    mass0 = model.body("torso").mass[0]
    for t, priv in enumerate(privs):
        lam = _levels_formula(kind, t, **params)
        assert priv["theta"]["mass_torso"] == pytest.approx(mass0 * (1 + lam * 0.5), rel=1e-12)
    cfg = _cfg("delay3", kind=kind, **params)
    privs, _ = _rollout(cfg)
    for t, priv in enumerate(privs):
        lam = _levels_formula(kind, t, **params)
        assert priv["theta"]["action_delay"] == int(round(lam * 3)), t


def test_mask_ramp_fades_the_sensor_and_reports_its_level():
    cfg = _cfg("delay1", kind="ramp", ramp_steps=8)
    privs, obs = _rollout(cfg, "C4")
    _, clean = _rollout(cfg, "C3")  # same dynamics, no observation half: the true readings
    for t in range(1, len(obs)):  # o_t is perturbed with λ at its own index t
        lam = _levels_formula("ramp", t, ramp_steps=8)
        assert privs[t - 1]["observation"]["mask"]["level"] == pytest.approx(lam)
        np.testing.assert_allclose(obs[t, 2], (1 - lam) * clean[t, 2], rtol=1e-6, atol=1e-7)


def test_ramp_of_length_zero_is_the_step_onset():
    step_privs, step_obs = _rollout(_cfg("mass1_5"))
    ramp_privs, ramp_obs = _rollout(_cfg("mass1_5", kind="ramp", ramp_steps=0))
    np.testing.assert_array_equal(step_obs, ramp_obs)  # same env, same row: exact
    assert [p["theta"] for p in step_privs] == [p["theta"] for p in ramp_privs]


def test_drift_stays_in_bounds_is_reproducible_and_paired_across_conditions():
    cfg = _cfg("friction0_5", kind="drift", drift_std=0.2, drift_bounds="[0.5,1.5]")
    walk = [p["theta"]["friction_scale"] for p in _rollout(cfg, "C4", seed=3)[0]]
    assert walk[:ONSET] == [1.0] * ONSET
    # friction factor = 1 + λ (0.5 - 1), λ in [0.5, 1.5] -> factor in [0.25, 0.75]
    assert all(0.25 - 1e-12 <= w <= 0.75 + 1e-12 for w in walk[ONSET:])
    assert len(set(walk[ONSET:])) > 5, "a drift that does not move"
    assert walk == [p["theta"]["friction_scale"] for p in _rollout(cfg, "C3", seed=3)[0]]
    assert walk != [p["theta"]["friction_scale"] for p in _rollout(cfg, "C4", seed=4)[0]]


def test_schedules_name_the_configuration_and_bad_values_are_one_line_errors():
    cfg = _cfg("mass1_5", kind="ramp", ramp_steps=100)
    assert half_names(cfg.stressor, cfg.env) == ("mask:1@ramp100", "mass:1.5@ramp100")
    for field, value, match in [
        ("kind", "sawtooth", "schedule.kind='sawtooth'"),
        ("ramp_steps", -1, "schedule.ramp_steps=-1"),
    ]:
        bad = _cfg("mass1_5", **{"kind": "ramp", field: value})
        with pytest.raises(EpistrapError, match=match):
            validate_stressor(bad.stressor, bad.env)
    bad = _cfg("mass1_5", kind="drift", drift_bounds="[2,1]")
    with pytest.raises(EpistrapError, match=r"drift_bounds=\[2, 1\]"):
        validate_stressor(bad.stressor, bad.env)
