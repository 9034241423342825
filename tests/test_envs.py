"""Every stressor changes the simulation exactly as claimed, and not before onset."""

from __future__ import annotations

import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from omegaconf import OmegaConf

import epistrap.envs  # noqa: F401  (registers ids)
from epistrap.envs import make_env, stressor_summary
from epistrap.envs import stressors as S
from epistrap.paths import conf_dir
from epistrap.utils import EpistrapError

warnings.filterwarnings("ignore")

# Bitwise comparisons here (assert_array_equal) are exact by construction: one env at a
# time, which MuJoCo steps deterministically from the same state with the same actions,
# arrays a wrapper copies, zeroes or writes back, or the same seeded noise draws; no batch
# rows, threads or kernels.


def load(group, name):
    cfg = OmegaConf.load(conf_dir() / group / f"{name}.yaml")
    cfg.pop("defaults", None)
    return cfg


WALKER = load("env", "walker2d")
WALKER.make_kwargs = {"terminate_when_unhealthy": False}  # long rollouts under random actions


def stressor(obs=(), dyn=(), onset=10, condition="C4"):
    return OmegaConf.create(
        {
            "name": "t",
            "onset": onset,
            "observation": list(obs),
            "dynamics": list(dyn),
            "condition": condition,
        }
    )


def actions(n, seed=0, dim=6):
    return np.random.default_rng(seed).uniform(-1, 1, size=(n, dim)).astype(np.float32)


def rollout(env, acts, seed=0):
    obs, info = env.reset(seed=seed)
    out, infos = [obs], [info]
    for a in acts:
        obs, r, term, trunc, info = env.step(a)
        out.append(obs)
        infos.append(info)
        if term or trunc:
            break
    return np.array(out), infos


def nominal(acts, seed=0):
    return rollout(make_env(WALKER, None), acts, seed)[0]


def test_mask_zeroes_selected_dims_from_onset_only():
    acts = actions(30)
    ref = nominal(acts)
    obs, _ = rollout(
        make_env(WALKER, stressor(obs=[{"kind": "mask", "dims": [2, 5]}], onset=10)), acts
    )
    n = min(len(ref), len(obs))
    np.testing.assert_array_equal(obs[:10], ref[:10])  # o_0..o_9 nominal
    assert np.all(obs[10:n, [2, 5]] == 0.0)
    others = [d for d in range(17) if d not in (2, 5)]
    np.testing.assert_array_equal(
        obs[10:n][:, others], ref[10:n][:, others]
    )  # observation half: dynamics untouched


def test_mask_n_takes_first_joint_angles():
    env = make_env(WALKER, stressor(obs=[{"kind": "mask", "n": 2}], onset=0))
    obs, _ = env.reset(seed=0)
    assert np.all(obs[[2, 3]] == 0.0) and obs[4] != 0.0


def test_noise_is_independent_per_dim_and_starts_at_onset():
    acts = actions(200)
    ref = nominal(acts)
    obs, _ = rollout(
        make_env(WALKER, stressor(obs=[{"kind": "noise", "std": 0.5}], onset=20)), acts
    )
    n = min(len(ref), len(obs))
    np.testing.assert_array_equal(obs[:20], ref[:20])
    noise = obs[20:n] - ref[20:n]
    assert noise.shape[0] > 50
    assert abs(noise.std() - 0.5) < 0.08
    corr = np.corrcoef(noise.T)
    off = corr[~np.eye(17, dtype=bool)]
    assert np.abs(off).max() < 0.45  # no shared component across dims


def test_noise_does_not_touch_base_env_rng():
    """Paired seeds: the stressed env starts from the same state as the nominal one."""
    e1 = make_env(WALKER, stressor(obs=[{"kind": "noise", "std": 1.0}], onset=0))
    e2 = make_env(WALKER, None)
    for seed in (3, 4):
        i1 = e1.reset(seed=seed)[1]["privileged"]["qpos"]
        i2 = e2.reset(seed=seed)[1]["privileged"]["qpos"]
        np.testing.assert_array_equal(i1, i2)


def test_drop_rate_and_stuck_hold():
    acts = actions(300)
    obs, _ = rollout(
        make_env(
            WALKER, stressor(obs=[{"kind": "drop", "prob": 0.3, "dims": [8, 9, 10]}], onset=0)
        ),
        acts,
    )
    frac = (obs[1:, [8, 9, 10]] == 0).mean()
    assert 0.2 < frac < 0.4
    obs, _ = rollout(
        make_env(WALKER, stressor(obs=[{"kind": "stuck", "dims": [3]}], onset=5)), acts[:20]
    )
    assert np.all(obs[5:, 3] == obs[4, 3]) and np.ptp(obs[:5, 3]) > 0


def test_observation_delay_shifts_observations():
    acts = actions(30)
    ref = nominal(acts)
    obs, _ = rollout(
        make_env(WALKER, stressor(obs=[{"kind": "obs_delay", "steps": 2}], onset=10)), acts
    )
    np.testing.assert_array_equal(obs[:10], ref[:10])
    np.testing.assert_array_equal(obs[10:20], ref[8:18])


@pytest.mark.parametrize("tau", [1, 3])
def test_action_delay_reproduces_undelayed_trajectory_shifted(tau):
    acts = actions(40)
    delayed, infos = rollout(
        make_env(WALKER, stressor(dyn=[{"kind": "action_delay", "steps": tau}], onset=0)), acts
    )
    shifted = np.concatenate([np.zeros((tau, 6), np.float32), acts])[: len(acts)]
    ref = rollout(make_env(WALKER, None), shifted)[0]
    n = min(len(ref), len(delayed))
    np.testing.assert_allclose(delayed[:n], ref[:n], atol=1e-12)
    assert infos[-1]["privileged"]["theta"]["action_delay"] == tau


def test_action_delay_after_onset_applies_pre_onset_history():
    acts = actions(30)
    onset, tau = 10, 2
    delayed = rollout(
        make_env(WALKER, stressor(dyn=[{"kind": "action_delay", "steps": tau}], onset=onset)), acts
    )[0]
    applied = np.concatenate([acts[:onset], acts[onset - tau : len(acts) - tau]])
    ref = rollout(make_env(WALKER, None), applied)[0]
    n = min(len(ref), len(delayed))
    np.testing.assert_allclose(delayed[:n], ref[:n], atol=1e-12)
    np.testing.assert_array_equal(delayed[: onset + 1], nominal(acts)[: onset + 1])


def _mass_env(scale=1.5, onset=10):
    return make_env(WALKER, stressor(dyn=[{"kind": "mass", "scale": scale}], onset=onset))


def test_mass_scales_mass_and_inertia_at_onset_and_reset_restores():
    env = _mass_env()
    model = env.unwrapped.model
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "torso")
    m0, i0, sub0 = model.body_mass[bid], model.body_inertia[bid].copy(), model.body_subtreemass[0]
    acts = actions(30)
    env.reset(seed=0)
    for t in range(10):
        env.step(acts[t])
        assert model.body_mass[bid] == m0  # not before onset
    env.step(acts[10])
    assert model.body_mass[bid] == pytest.approx(1.5 * m0)
    np.testing.assert_allclose(model.body_inertia[bid], 1.5 * i0)
    assert model.body_subtreemass[0] == pytest.approx(sub0 + 0.5 * m0)  # mj_setConst ran
    for _ in range(3):  # absolute, never cumulative, and restored on reset
        env.reset(seed=0)
        assert model.body_mass[bid] == m0
        for t in range(12):
            env.step(acts[t])
        assert model.body_mass[bid] == pytest.approx(1.5 * m0)


def test_mass_changes_trajectory_only_after_onset():
    acts = actions(40)
    ref = nominal(acts)
    obs, infos = rollout(_mass_env(scale=2.0), acts)
    np.testing.assert_array_equal(obs[:11], ref[:11])
    n = min(len(ref), len(obs))
    assert np.abs(obs[12:n] - ref[12:n]).max() > 1e-3
    assert (
        infos[-1]["privileged"]["theta"]["mass_torso"]
        > infos[0]["privileged"]["theta"]["mass_torso"]
    )


def test_mass_setconst_does_not_touch_env_data():
    env = _mass_env(onset=0)
    env.reset(seed=0)
    data = env.unwrapped.data
    qpos, qvel = data.qpos.copy(), data.qvel.copy()
    wrapper = env
    while not isinstance(wrapper, S.BodyMassScale):
        wrapper = wrapper.env
    wrapper.apply_level(1.0)
    np.testing.assert_array_equal(qpos, data.qpos)
    np.testing.assert_array_equal(qvel, data.qvel)


def test_friction_scales_every_geom_and_changes_motion():
    env = make_env(WALKER, stressor(dyn=[{"kind": "friction", "scale": 0.1}], onset=5))
    model = env.unwrapped.model
    f0 = model.geom_friction[:, 0].copy()
    acts = actions(120, seed=1)
    obs, _ = rollout(env, acts)
    np.testing.assert_allclose(model.geom_friction[:, 0], 0.1 * f0)
    ref = nominal(acts)
    n = min(len(ref), len(obs))
    np.testing.assert_array_equal(obs[:6], ref[:6])
    assert np.abs(obs[6:n] - ref[6:n]).max() > 1e-3
    env.reset(seed=0)
    np.testing.assert_array_equal(model.geom_friction[:, 0], f0)


def test_gear_and_gravity_scale():
    env = make_env(
        WALKER,
        stressor(dyn=[{"kind": "gear", "scale": 0.6}, {"kind": "gravity", "scale": 1.2}], onset=3),
    )
    model = env.unwrapped.model
    g0, grav0 = model.actuator_gear[:, 0].copy(), model.opt.gravity.copy()
    acts = actions(20)
    obs, _ = rollout(env, acts)
    np.testing.assert_allclose(model.actuator_gear[:, 0], 0.6 * g0)
    np.testing.assert_allclose(model.opt.gravity, 1.2 * grav0)
    ref = nominal(acts)
    np.testing.assert_array_equal(obs[:4], ref[:4])
    assert np.abs(obs[5:] - ref[5 : len(obs)]).max() > 1e-4
    env.reset()
    np.testing.assert_array_equal(model.actuator_gear[:, 0], g0)


def test_conditions_select_halves():
    comb = load("stressor", "combined")
    names = {}
    for cond in ("C1", "C2", "C3", "C4"):
        env, kinds = make_env(WALKER, comb, cond), []
        while isinstance(env, gym.Wrapper):
            kinds.append(type(env).__name__)
            env = env.env
        names[cond] = kinds
    assert (
        "MaskObservation" not in names["C1"] + names["C3"]
        and "ActionDelay" not in names["C1"] + names["C2"]
    )
    assert "MaskObservation" in names["C2"] and "ActionDelay" in names["C3"]
    assert {"MaskObservation", "ActionDelay"} <= set(names["C4"])
    s = stressor_summary(comb, WALKER, 17, "C4")
    assert s == {"masked_dims": [2], "delay_steps": 1, "obs_dim": 17}


@pytest.mark.parametrize("cond", ["C1", "C2", "C3", "C4"])
def test_registered_ids_pass_gymnasium_env_checker(cond):
    env = gym.make(f"epistrap/Walker2d-{cond}-v0")
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert "privileged" in info and info["privileged"]["t"] == 0


def test_other_envs_registered():
    for title in ("Hopper", "HalfCheetah", "Ant"):
        env = gym.make(f"epistrap/{title}-C4-v0")
        obs, _ = env.reset(seed=0)
        for _ in range(55):
            obs, *_ = env.step(env.action_space.sample())
        assert "privileged" in env.step(env.action_space.sample())[4]


@pytest.mark.parametrize(
    "st, match",
    [
        (stressor(onset=-1), "onset=-1"),
        (stressor(dyn=[{"kind": "action_delay", "steps": -2}]), "steps=-2"),
        (stressor(obs=[{"kind": "mask", "dims": [17]}]), "contains 17"),
        (stressor(obs=[{"kind": "blur"}]), "'blur'"),
        (stressor(dyn=[{"kind": "mass", "scale": 1.5, "body": "wing"}]), "'wing'"),
        (stressor(dyn=[{"kind": "mass", "scale": 0.0}]), "scale=0.0"),
        (stressor(condition="C5"), "'C5'"),
    ],
)
def test_bad_stressor_values_give_one_line_errors(st, match):
    with pytest.raises(EpistrapError, match=match) as e:
        make_env(WALKER, st)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize(
    "p, read",
    [
        ({"kind": "friction", "scale": 0.5}, lambda m: m.geom_friction[:, 0].copy()),
        ({"kind": "gear", "scale": 0.6}, lambda m: m.actuator_gear[:, 0].copy()),
        ({"kind": "gravity", "scale": 1.5}, lambda m: m.opt.gravity.copy()),
        (
            {"kind": "mass", "scale": 2.0},
            lambda m: np.concatenate([m.body_mass, m.body_inertia.ravel()]),
        ),
    ],
)
def test_every_dynamics_stressor_is_absolute_and_restored_over_many_episodes(p, read):
    """Values are nominal x scale after onset in every episode (never compounded) and exactly
    nominal after each reset; the expectation is computed from the untouched nominal model."""
    env = make_env(WALKER, stressor(dyn=[p], onset=3))
    model = env.unwrapped.model
    nominal_values = read(model)
    scaled = {
        "friction": lambda v: v * 0.5,
        "gear": lambda v: v * 0.6,
        "gravity": lambda v: v * 1.5,
    }
    acts = actions(8)
    for episode in range(4):
        env.reset(seed=episode)
        np.testing.assert_array_equal(read(model), nominal_values)
        for a in acts:
            env.step(a)
        after = read(model)
        if p["kind"] == "mass":
            bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "torso")
            want = nominal_values.copy()
            want[bid] *= 2.0
            n = len(model.body_mass)
            want[n + 3 * bid : n + 3 * bid + 3] *= 2.0
            np.testing.assert_allclose(after, want)
        else:
            np.testing.assert_allclose(after, scaled[p["kind"]](nominal_values))
    env.reset(seed=99)
    np.testing.assert_array_equal(read(model), nominal_values)


def test_envs_built_from_one_compiled_model_step_as_freshly_built_ones():
    """``compiled_models`` (the evaluator's 32 envs per job): copies of one compiled model, the
    same episode bit for bit as an env that parsed its XML itself, and the patch undone."""
    from epistrap.compose import compose_config
    from epistrap.envs.make import compiled_models

    cfg = compose_config(
        "evaluate", ["+stressor=combined", "+dynamics=mass1_5", "stressor.onset=5"]
    )
    env_cfg, stressor = cfg.env, cfg.stressor
    original = mujoco.MjModel.from_xml_path
    fresh = make_env(env_cfg, stressor)
    with compiled_models():
        copies = [make_env(env_cfg, stressor) for _ in range(3)]
        assert mujoco.MjModel.from_xml_path is not original
    assert mujoco.MjModel.from_xml_path is original
    copies[0].unwrapped.model.body_mass[:] *= 2  # each env owns its copy
    assert np.array_equal(copies[1].unwrapped.model.body_mass, fresh.unwrapped.model.body_mass)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (60, 6))
    runs = []
    for env in (fresh, copies[1], copies[2]):
        obs, _ = env.reset(seed=3)
        traj = [obs]
        for a in actions:
            obs, r, term, trunc, _ = env.step(a)
            traj.append(np.append(obs, r))
            if term or trunc:
                break
        runs.append(traj)
    assert all(len(r) == len(runs[0]) for r in runs)
    for other in runs[1:]:
        assert all(np.array_equal(x, y) for x, y in zip(runs[0], other, strict=True))
