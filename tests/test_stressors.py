"""envs/stressors.py wrapper by wrapper on MuJoCo Walker2d-v5, against what the docstrings
promise: the onset step, the perturbed values (recomputed here from the nominal ones), the
privileged record, seeded streams, and exact restoration over several episodes (#13: the tests
the module's mutation score is measured with)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from epistrap.envs import stressors as S

# Bitwise comparisons here (assert_array_equal) are exact by construction: one env at a
# time, which MuJoCo steps deterministically from the same state with the same actions,
# arrays a wrapper copies, zeroes or writes back, or the same seeded noise draws; no batch
# rows, threads or kernels.

ONSET = 3


def _base(onset=ONSET):
    return S.PrivilegedChannel(gym.make("Walker2d-v5"), onset)


def _run(env, steps=6, seed=0, action=None):
    obs, info = env.reset(seed=seed)
    out = [(obs, info)]
    for t in range(steps):
        a = np.full(6, 0.1 * (t + 1)) if action is None else action
        obs, _, _, _, info = env.step(a)
        out.append((obs, info))
    return out


def _nominal(steps=6, seed=0):
    return [o for o, _ in _run(_base(), steps, seed)]


def test_privileged_channel_records_the_true_state_and_the_clock():
    env = _base()
    rows = _run(env)
    data = env.unwrapped.data
    for t, (obs, info) in enumerate(rows):
        p = info["privileged"]
        np.testing.assert_array_equal(p["state"], obs)
        assert p["t"] == t and p["onset_active"] == (t >= ONSET)
        assert p["theta"] == {} and p["observation"] == {}
        assert p["vx"] == pytest.approx(p["qvel"][0])
    last = rows[-1][1]["privileged"]
    np.testing.assert_array_equal(last["qpos"], data.qpos)
    assert (
        last["qpos"] is not data.qpos and rows[0][1]["privileged"]["qpos"][1] != data.qpos[1]
    )  # copies
    assert env.active and env.t == 6
    env.reset(seed=1)
    assert env.t == 0 and not env.active


def test_mask_zeroes_its_dims_from_the_onset_step_and_records_them():
    env = S.MaskObservation(_base(), [2, 5], ONSET)
    nominal = _nominal()
    for t, (obs, info) in enumerate(_run(env)):
        expect = nominal[t].copy()
        if t >= ONSET:
            expect[[2, 5]] = 0.0
        np.testing.assert_array_equal(obs, expect)
        assert info["privileged"]["observation"]["mask"] == {
            "masked_dims": [2, 5],
            "active": t >= ONSET,
            "level": float(t >= ONSET),
        }
        np.testing.assert_array_equal(info["privileged"]["state"], nominal[t])  # truth unmasked


def test_noise_is_seeded_per_episode_and_touches_only_its_dims():
    nominal = _nominal(seed=7)
    env = S.GaussianNoise(_base(), 0.5, [1, 4], ONSET)
    rows = _run(env, seed=7)
    rng = np.random.default_rng([7, 0x5EED])
    for t, (obs, info) in enumerate(rows):
        expect = nominal[t].copy()
        if t >= ONSET:
            expect[[1, 4]] += rng.normal(0.0, 0.5, size=2)
        np.testing.assert_allclose(
            obs, expect, rtol=0, atol=1e-12
        )  # nominal dynamics: noise is on o only
        assert info["privileged"]["observation"]["noise"] == {
            "std": 0.5 if t >= ONSET else 0.0,
            "level": float(t >= ONSET),
        }
    again = _run(S.GaussianNoise(_base(), 0.5, [1, 4], ONSET), seed=7)
    np.testing.assert_array_equal(again[-1][0], rows[-1][0])
    other = _run(S.GaussianNoise(_base(), 0.5, [1, 4], ONSET), seed=8)
    assert not np.allclose(
        other[-1][0][[1, 4]] - _nominal(seed=8)[-1][[1, 4]],
        rows[-1][0][[1, 4]] - nominal[-1][[1, 4]],
    )
    everywhere = _run(S.GaussianNoise(_base(), 0.5, None, ONSET), seed=7)
    assert np.all(everywhere[-1][0] != nominal[-1])


def test_drop_reads_zero_with_its_probability_and_reports_the_dropped_dims():
    nominal = _nominal()
    never = _run(S.DropSensors(_base(), 0.0, None, ONSET))
    np.testing.assert_array_equal(never[-1][0], nominal[-1])
    env = S.DropSensors(_base(), 1.0, [0, 3], ONSET)
    for t, (obs, info) in enumerate(_run(env)):
        expect = nominal[t].copy()
        if t >= ONSET:
            expect[[0, 3]] = 0.0
        np.testing.assert_array_equal(obs, expect)
        assert info["privileged"]["observation"]["drop"] == {
            "dropped_dims": [0, 3] if t >= ONSET else [],
            "prob": 1.0 if t >= ONSET else 0.0,
            "level": float(t >= ONSET),
        }
    half = S.DropSensors(_base(), 0.5, None, 0)
    rows = _run(half, steps=40, seed=2)
    rng = np.random.default_rng([2, 0xD209])
    for obs, info in rows:
        dropped = np.flatnonzero(rng.random(17) < 0.5).tolist()
        assert info["privileged"]["observation"]["drop"]["dropped_dims"] == dropped
        assert np.all(obs[dropped] == 0.0)
    share = (
        np.mean([len(i["privileged"]["observation"]["drop"]["dropped_dims"]) for _, i in rows]) / 17
    )
    assert 0.35 < share < 0.65


def test_stuck_holds_the_last_pre_onset_reading_and_the_first_one_at_onset_zero():
    nominal = _nominal()
    rows = _run(S.StuckSensors(_base(), [1, 2], ONSET))
    for t, (obs, _) in enumerate(rows):
        expect = nominal[t].copy()
        if t >= ONSET:
            expect[[1, 2]] = nominal[ONSET - 1][[1, 2]]
        np.testing.assert_array_equal(obs, expect)
    env = S.StuckSensors(_base(0), [1], 0)
    rows = _run(env)
    assert all(o[1] == nominal[0][1] for o, _ in rows)
    second = _run(env, seed=5)  # reset forgets the held value
    assert second[-1][0][1] == _nominal(seed=5)[0][1]


@pytest.mark.parametrize("steps", [1, 2])
def test_observation_delay_shows_the_reading_from_steps_ago(steps):
    nominal = _nominal()
    rows = _run(S.ObservationDelay(_base(), steps, ONSET))
    for t, (obs, _) in enumerate(rows):
        expect = nominal[t] if t < ONSET else nominal[max(t - steps, 0)]
        np.testing.assert_array_equal(obs, expect)
    rows0 = _run(S.ObservationDelay(_base(0), 2, 0))
    for t, (obs, _) in enumerate(rows0):
        np.testing.assert_array_equal(obs, nominal[max(t - 2, 0)])  # o_0 repeated while t < steps


class _Recorder(gym.Wrapper):
    def __init__(self, env):
        super().__init__(env)
        self.seen = []

    def step(self, action):
        self.seen.append(np.array(action, copy=True))
        return self.env.step(action)


@pytest.mark.parametrize("steps", [1, 3])
def test_action_delay_applies_the_action_from_steps_ago_from_onset_on(steps):
    rec = _Recorder(_base())
    env = S.ActionDelay(rec, steps, ONSET)
    sent = [np.full(6, 0.1 * (t + 1)) for t in range(8)]
    env.reset(seed=0)
    infos = [env.step(a)[4] for a in sent]
    for t in range(8):
        expect = sent[t] if t < ONSET else (sent[t - steps] if t - steps >= 0 else np.zeros(6))
        np.testing.assert_array_equal(rec.seen[t], expect)
        assert infos[t]["privileged"]["theta"]["action_delay"] == (steps if t >= ONSET else 0)
    env.reset(seed=0)  # the FIFO starts from zeros again
    rec.seen.clear()
    for a in sent[: ONSET + 1]:
        env.step(a)
    np.testing.assert_array_equal(
        rec.seen[ONSET], sent[ONSET - steps] if ONSET - steps >= 0 else np.zeros(6)
    )
    zero = _Recorder(_base())
    env0 = S.ActionDelay(zero, 0, 0)
    env0.reset(seed=0)
    env0.step(sent[0])
    np.testing.assert_array_equal(zero.seen[0], sent[0])


def _dynamics_episodes(env, read, episodes=3, steps=6):
    """``read()`` before reset, then after each step, over several episodes."""
    values = []
    for ep in range(episodes):
        env.reset(seed=ep)
        row = [read()]
        for _t in range(steps):
            env.step(np.zeros(6))
            row.append(read())
        values.append(row)
    return values


def _check_onset_and_restore(values, nominal, perturbed):
    for row in values:  # every episode: nominal until the onset step, then perturbed (absolute)
        for t, v in enumerate(row):
            np.testing.assert_allclose(v, perturbed if t > ONSET else nominal, rtol=0, atol=0)


def test_mass_scales_mass_and_inertia_absolutely_and_restores_exactly():
    env = S.BodyMassScale(_base(), "torso", 1.5, ONSET)
    m = env.model
    bid = env.body_id
    mass0, inertia0 = float(m.body_mass[bid]), m.body_inertia[bid].copy()
    total0 = float(m.body_subtreemass[0])
    vals = _dynamics_episodes(env, lambda: np.r_[m.body_mass[bid], m.body_inertia[bid]])
    _check_onset_and_restore(vals, np.r_[mass0, inertia0], np.r_[mass0 * 1.5, inertia0 * 1.5])
    env.step(np.zeros(6))
    assert float(m.body_subtreemass[0]) == pytest.approx(total0 + 0.5 * mass0)  # mj_setConst ran
    assert env.truth() == {"mass_torso": pytest.approx(mass0 * 1.5)}
    env.reset(seed=0)
    assert float(m.body_subtreemass[0]) == pytest.approx(total0) and env.truth() == {
        "mass_torso": mass0
    }
    with pytest.raises(ValueError, match="unknown body 'tail'"):
        S.BodyMassScale(_base(), "tail", 1.5, ONSET)


def test_friction_scales_every_geom_and_restores_exactly():
    env = S.FrictionScale(_base(), 0.5, ONSET)
    f0 = env.model.geom_friction[:, 0].copy()
    other0 = env.model.geom_friction[:, 1:].copy()
    vals = _dynamics_episodes(env, lambda: env.model.geom_friction[:, 0].copy())
    _check_onset_and_restore(vals, f0, f0 * 0.5)
    np.testing.assert_array_equal(
        env.model.geom_friction[:, 1:], other0
    )  # torsional/rolling untouched
    env.reset(seed=0)
    infos = [
        env.step(np.zeros(6))[4]["privileged"]["theta"]["friction_scale"] for _ in range(ONSET + 2)
    ]
    assert infos == [1.0] * ONSET + [0.5, 0.5]


def test_gear_scales_the_chosen_actuators_and_restores_exactly():
    env = S.GearScale(_base(), 0.6, [1, 4], ONSET)
    g0 = env.model.actuator_gear[:, 0].copy()
    expect = g0.copy()
    expect[[1, 4]] *= 0.6
    vals = _dynamics_episodes(env, lambda: env.model.actuator_gear[:, 0].copy())
    _check_onset_and_restore(vals, g0, expect)
    assert env.truth() == {"gear": pytest.approx(expect[[1, 4]].tolist())}
    all_env = S.GearScale(_base(), 0.5, None, 0)
    assert all_env.idx.tolist() == list(range(6))
    all_env.reset(seed=0)
    info = all_env.step(np.zeros(6))[4]
    assert info["privileged"]["theta"]["gear"] == pytest.approx((g0 * 0.5).tolist())


def test_gravity_scales_and_restores_exactly():
    env = S.GravityScale(_base(), 1.2, ONSET)
    g0 = env.model.opt.gravity.copy()
    vals = _dynamics_episodes(env, lambda: env.model.opt.gravity.copy())
    _check_onset_and_restore(vals, g0, g0 * 1.2)
    assert env.truth() == {"gravity": pytest.approx((g0 * 1.2).tolist())}


def test_dynamics_before_onset_are_exactly_nominal_and_then_diverge():
    nominal = _nominal(steps=8)
    rows = _run(S.FrictionScale(_base(), 0.1, ONSET), steps=8)
    heavy = _run(S.GravityScale(_base(), 2.0, ONSET), steps=8)
    for t in range(ONSET + 1):  # o_{onset} came from the last nominal step
        np.testing.assert_array_equal(heavy[t][0], nominal[t])
        np.testing.assert_array_equal(rows[t][0], nominal[t])
    assert not np.allclose(heavy[-1][0], nominal[-1])
    assert not np.allclose(rows[-1][0], nominal[-1])


def test_action_delay_keeps_its_own_copy_of_each_action():
    rec = _Recorder(_base(0))
    env = S.ActionDelay(rec, 1, 0)
    env.reset(seed=0)
    a = np.full(6, 0.3)
    env.step(a)
    a[:] = -0.9  # the caller reuses its buffer (vector envs and policies do)
    env.step(a)
    np.testing.assert_array_equal(rec.seen[1], np.full(6, 0.3))


def test_drop_reports_nothing_before_onset_in_a_later_episode():
    env = S.DropSensors(_base(), 1.0, [0, 3], ONSET)
    _run(env)  # past onset: dims were dropped
    _, info = env.reset(seed=1)
    assert info["privileged"]["observation"]["drop"]["dropped_dims"] == []


@pytest.mark.parametrize(
    "make", [lambda e: S.GaussianNoise(e, 0.1, None, 0), lambda e: S.DropSensors(e, 0.5, None, 0)]
)
def test_random_stressors_work_without_a_reset_seed(make):
    env = make(_base(0))
    obs0, info = env.reset()  # no seed: the wrapper's own unseeded generator
    assert obs0.shape == (17,) and not np.array_equal(
        obs0, info["privileged"]["state"]
    )  # perturbed all the same


@pytest.mark.parametrize("cls", [S.MaskObservation, S.StuckSensors])
def test_an_empty_dim_list_perturbs_nothing(cls):
    rows = _run(cls(_base(0), [], 0))  # randomize draws "mask 0 angles"
    np.testing.assert_array_equal(rows[-1][0], _nominal()[-1])


def test_stressors_record_truth_without_a_privileged_channel_underneath():
    obs_env = S.MaskObservation(gym.make("Walker2d-v5"), [1], 0)
    _, info = obs_env.reset(seed=0)
    assert info["privileged"]["observation"]["mask"] == {
        "masked_dims": [1],
        "active": True,
        "level": 1.0,
    }
    dyn_env = S.GravityScale(gym.make("Walker2d-v5"), 2.0, 0)
    _, info = dyn_env.reset(seed=0)
    assert info["privileged"]["theta"]["gravity"] == pytest.approx([0.0, 0.0, -9.81])
    info = dyn_env.step(np.zeros(6))[4]
    assert info["privileged"] == {
        "theta": {"gravity": pytest.approx([0.0, 0.0, -19.62])},
        "observation": {},
    }
