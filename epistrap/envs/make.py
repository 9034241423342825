"""``make_env(env_cfg, stressor_cfg, condition)``: a nominal MuJoCo env wrapped in the halves of a
stressor that the condition selects (C1 none, C2 observation, C3 dynamics, C4 both).

Wrapper order, inside out: base env -> PrivilegedChannel (true state) -> dynamics half ->
observation half, so the privileged state is the one before any sensor fault.
"""

from __future__ import annotations

from typing import Any, Mapping

import gymnasium as gym

from epistrap.envs import stressors as S
from epistrap.utils import EpistrapError

CONDITIONS = ("C1", "C2", "C3", "C4")
OBSERVATION_KINDS = ("mask", "noise", "drop", "stuck", "obs_delay")
DYNAMICS_KINDS = ("action_delay", "mass", "friction", "gear", "gravity")


def _get(cfg: Any, key: str, default: Any = None) -> Any:
    if cfg is None:
        return default
    if isinstance(cfg, Mapping):
        return cfg.get(key, default)
    return getattr(cfg, key, default)


def condition_halves(condition: str) -> tuple[bool, bool]:
    """(observation half on, dynamics half on) for a condition name."""
    if condition not in CONDITIONS:
        raise EpistrapError(f"unknown condition {condition!r}: expected one of {', '.join(CONDITIONS)}")
    return condition in ("C2", "C4"), condition in ("C3", "C4")


def masked_dims(p: Any, env_cfg: Any) -> list[int]:
    """Dims a mask/stuck perturbation hides: explicit ``dims`` or the first ``n`` joint angles."""
    dims = list(_get(p, "dims", []) or [])
    if dims:
        return [int(d) for d in dims]
    n = int(_get(p, "n", 1))
    return [int(d) for d in list(_get(env_cfg, "joint_angle_dims", []))[:n]]


def describe_half(half: Any, env_cfg: Any = None) -> str:
    """Canonical short name of a stressor half, e.g. ``mask:1``, ``action_delay:2+mass:1.5``."""
    parts = []
    for p in half or []:
        kind = _get(p, "kind")
        if kind in ("mask", "stuck"):
            dims = list(_get(p, "dims", []) or [])
            parts.append(f"{kind}:{len(dims) if dims else int(_get(p, 'n', 1))}")
        elif kind == "noise":
            parts.append(f"noise:{float(_get(p, 'std')):g}")
        elif kind == "drop":
            parts.append(f"drop:{float(_get(p, 'prob')):g}")
        elif kind in ("obs_delay", "action_delay"):
            parts.append(f"{kind}:{int(_get(p, 'steps'))}")
        else:
            parts.append(f"{kind}:{float(_get(p, 'scale')):g}")
    return "+".join(parts) if parts else "none"


def half_names(stressor: Any, env_cfg: Any = None) -> tuple[str, str]:
    """(observation half, dynamics half) canonical names; ("none", "none") without a stressor."""
    if stressor is None:
        return "none", "none"
    return describe_half(_get(stressor, "observation", []), env_cfg), describe_half(_get(stressor, "dynamics", []), env_cfg)


def configuration_id(cfg: Any) -> str:
    """``env|observation half|dynamics half|seedN`` (or ``cfg.configuration_id`` when set)."""
    obs, dyn = half_names(cfg.stressor, cfg.env)
    return cfg.configuration_id or f"{cfg.env.name}|{obs}|{dyn}|seed{cfg.seed}"


def validate_stressor(stressor: Any, env_cfg: Any, obs_dim: int | None = None, model=None) -> None:
    """One-line EpistrapError naming the bad value, before any env is built with it."""
    if stressor is None:
        return
    onset = int(_get(stressor, "onset", 0))
    if onset < 0:
        raise EpistrapError(f"stressor.onset={onset}: onset must be >= 0")
    cond = _get(stressor, "condition", "C4")
    condition_halves(cond)
    for half, kinds in (("observation", OBSERVATION_KINDS), ("dynamics", DYNAMICS_KINDS)):
        for i, p in enumerate(_get(stressor, half, []) or []):
            key = f"stressor.{half}.{i}"
            kind = _get(p, "kind")
            if kind not in kinds:
                raise EpistrapError(
                    f"{key}.kind={kind!r}: unknown {half} perturbation (expected one of {', '.join(kinds)})"
                )
            if kind in ("action_delay", "obs_delay") and int(_get(p, "steps")) < 0:
                raise EpistrapError(f"{key}.steps={_get(p, 'steps')}: delay must be >= 0 steps")
            if kind in ("mass", "friction", "gear") and float(_get(p, "scale")) <= 0:  # gravity may flip sign
                raise EpistrapError(f"{key}.scale={_get(p, 'scale')}: scale must be > 0")
            if kind == "noise" and float(_get(p, "std")) < 0:
                raise EpistrapError(f"{key}.std={_get(p, 'std')}: noise std must be >= 0")
            if kind == "drop" and not 0.0 <= float(_get(p, "prob")) <= 1.0:
                raise EpistrapError(f"{key}.prob={_get(p, 'prob')}: probability must be in [0, 1]")
            if kind in ("mask", "stuck"):
                n = int(_get(p, "n", 1))
                n_joint = len(list(_get(env_cfg, "joint_angle_dims", [])))
                if not (_get(p, "dims") or []) and not 0 <= n <= n_joint:
                    raise EpistrapError(f"{key}.n={n}: env {_get(env_cfg, 'name')} has {n_joint} joint-angle dims")
            if kind in ("mask", "stuck"):
                dims = masked_dims(p, env_cfg)
            else:
                dims = list(_get(p, "dims", []) or []) if half == "observation" else []
            if obs_dim is not None:
                for d in dims:
                    if not 0 <= int(d) < obs_dim:
                        raise EpistrapError(
                            f"{key}.dims contains {d}: observation index out of range for obs dim {obs_dim}"
                        )
            if kind == "mass" and model is not None:
                import mujoco

                body = _get(p, "body") or _get(env_cfg, "torso_body", "torso")
                if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body) < 0:
                    raise EpistrapError(f"{key}.body={body!r}: no such body in {_get(env_cfg, 'gym_id')}")
            if kind == "gear" and model is not None:
                for a in _get(p, "actuators", []) or []:
                    if not 0 <= int(a) < model.nu:
                        raise EpistrapError(f"{key}.actuators contains {a}: env has {model.nu} actuators")


def make_base_env(env_cfg: Any, **overrides) -> gym.Env:
    kwargs = dict(_get(env_cfg, "make_kwargs", {}) or {})
    kwargs.update(overrides)
    try:
        return gym.make(
            _get(env_cfg, "gym_id"), max_episode_steps=int(_get(env_cfg, "max_episode_steps", 1000)), **kwargs
        )
    except gym.error.Error as e:
        raise EpistrapError(f"env.gym_id={_get(env_cfg, 'gym_id')!r}: {e}") from None


def _dynamics_wrapper(env: gym.Env, p: Any, env_cfg: Any, onset: int) -> gym.Env:
    kind = _get(p, "kind")
    if kind == "action_delay":
        return S.ActionDelay(env, int(_get(p, "steps")), onset)
    if kind == "mass":
        body = _get(p, "body") or _get(env_cfg, "torso_body", "torso")
        return S.BodyMassScale(env, body, float(_get(p, "scale")), onset)
    if kind == "friction":
        return S.FrictionScale(env, float(_get(p, "scale")), onset)
    if kind == "gear":
        return S.GearScale(env, float(_get(p, "scale")), list(_get(p, "actuators", []) or []), onset)
    if kind == "gravity":
        return S.GravityScale(env, float(_get(p, "scale")), onset)
    raise EpistrapError(f"unknown dynamics perturbation kind {kind!r}")


def _observation_wrapper(env: gym.Env, p: Any, env_cfg: Any, onset: int) -> gym.Env:
    kind = _get(p, "kind")
    dims = list(_get(p, "dims", []) or [])
    if kind == "mask":
        return S.MaskObservation(env, masked_dims(p, env_cfg), onset)
    if kind == "stuck":
        return S.StuckSensors(env, masked_dims(p, env_cfg), onset)
    if kind == "noise":
        return S.GaussianNoise(env, float(_get(p, "std")), dims, onset)
    if kind == "drop":
        return S.DropSensors(env, float(_get(p, "prob")), dims, onset)
    if kind == "obs_delay":
        return S.ObservationDelay(env, int(_get(p, "steps")), onset)
    raise EpistrapError(f"unknown observation perturbation kind {kind!r}")


def make_env(env_cfg: Any, stressor_cfg: Any = None, condition: str | None = None, **make_kwargs) -> gym.Env:
    """Build the env for one condition. ``condition`` None = the stressor's own ``condition``
    field (train); no stressor = C1."""
    env = make_base_env(env_cfg, **make_kwargs)
    onset = int(_get(stressor_cfg, "onset", 0)) if stressor_cfg is not None else 0
    validate_stressor(stressor_cfg, env_cfg, env.observation_space.shape[0], env.unwrapped.model)
    env = S.PrivilegedChannel(env, onset)
    if stressor_cfg is None:
        return env
    condition = condition or _get(stressor_cfg, "condition", "C4")
    obs_on, dyn_on = condition_halves(condition)
    if dyn_on:
        for p in _get(stressor_cfg, "dynamics", []) or []:
            env = _dynamics_wrapper(env, p, env_cfg, onset)
    if obs_on:
        for p in _get(stressor_cfg, "observation", []) or []:
            env = _observation_wrapper(env, p, env_cfg, onset)
    return env


def stressor_summary(stressor_cfg: Any, env_cfg: Any, obs_dim: int, condition: str) -> dict:
    """What kappa's sigma_s needs to know of a condition: masked dims and action delay in force
    after onset (paper Eq. sigma_s). Noise/drop count as no masked dims (documented limitation)."""
    obs_on, dyn_on = condition_halves(condition)
    masked: list[int] = []
    delay = 0
    if stressor_cfg is not None:
        if obs_on:
            for p in _get(stressor_cfg, "observation", []) or []:
                if _get(p, "kind") in ("mask", "stuck"):
                    masked += masked_dims(p, env_cfg)
        if dyn_on:
            for p in _get(stressor_cfg, "dynamics", []) or []:
                if _get(p, "kind") == "action_delay":
                    delay += int(_get(p, "steps"))
    return {"masked_dims": sorted(set(masked)), "delay_steps": delay, "obs_dim": obs_dim}
