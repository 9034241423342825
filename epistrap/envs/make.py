"""``make_env(env_cfg, stressor_cfg, condition)``: a nominal MuJoCo env wrapped in the halves of a
stressor that the condition selects (C1 none, C2 observation, C3 dynamics, C4 both).

Wrapper order, inside out: base env -> PrivilegedChannel (true state) -> dynamics half ->
observation half, so the privileged state is the one before any sensor fault.
"""

from __future__ import annotations

import copy
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import gymnasium as gym

from epistrap.contracts import CONDITIONS
from epistrap.envs import stressors as S
from epistrap.envs.perturbations import HALVES, entry_of, lookup
from epistrap.envs.schedules import make_schedule, validate_schedule
from epistrap.utils import EpistrapError
from epistrap.utils.config import get


def _items(stressor: Any, half: str):
    """(config key, registry entry, perturbation config) of each perturbation of one half."""
    for i, p in enumerate(get(stressor, half, []) or []):
        key = f"stressor.{half}.{i}"
        yield key, lookup(p, half, key), p


def condition_halves(condition: str) -> tuple[bool, bool]:
    """(observation half on, dynamics half on) for a condition name."""
    if condition not in CONDITIONS:
        raise EpistrapError(
            f"unknown condition {condition!r}: expected one of {', '.join(CONDITIONS)}"
        )
    return condition in ("C2", "C4"), condition in ("C3", "C4")


def condition_of(obs_on: bool, dyn_on: bool) -> str:
    """The condition whose halves are (observation on, dynamics on): inverse of
    :func:`condition_halves`."""
    return CONDITIONS[int(bool(obs_on)) + 2 * int(bool(dyn_on))]


def describe_half(half: Any, env_cfg: Any = None) -> str:
    """Canonical short name of a stressor half, e.g. ``mask:1``, ``action_delay:2+mass:1.5``."""
    parts = [
        entry_of(p).describe(p, env_cfg) + make_schedule(get(p, "schedule"), 0).suffix()
        for p in half or []
    ]
    return "+".join(parts) if parts else "none"


def half_names(stressor: Any, env_cfg: Any = None) -> tuple[str, str]:
    """(observation half, dynamics half) canonical names; ("none", "none") without a stressor."""
    if stressor is None:
        return "none", "none"
    return describe_half(get(stressor, "observation", []), env_cfg), describe_half(
        get(stressor, "dynamics", []), env_cfg
    )


def configuration_id(cfg: Any) -> str:
    """``env|observation half|dynamics half|seedN`` (or ``cfg.configuration_id`` when set)."""
    obs, dyn = half_names(cfg.stressor, cfg.env)
    return cfg.configuration_id or f"{cfg.env.name}|{obs}|{dyn}|seed{cfg.seed}"


def validate_stressor(stressor: Any, env_cfg: Any, obs_dim: int | None = None, model=None) -> None:
    """One-line EpistrapError naming the bad value, before any env is built with it."""
    if stressor is None:
        return
    onset = int(get(stressor, "onset", 0))
    if onset < 0:
        raise EpistrapError(f"stressor.onset={onset}: onset must be >= 0")
    condition_halves(get(stressor, "condition", "C4"))
    for half in HALVES:
        for key, entry, p in _items(stressor, half):
            entry.validate(p, env_cfg, key, obs_dim, model)
            validate_schedule(get(p, "schedule"), key)
            for d in entry.observation_dims(p, env_cfg) if obs_dim is not None else []:
                if not 0 <= int(d) < obs_dim:
                    raise EpistrapError(
                        f"{key}.dims contains {d}: observation index out of range for obs dim "
                        f"{obs_dim}"
                    )


@contextmanager
def compiled_models() -> Iterator[None]:
    """While open, MuJoCo envs built by :func:`make_base_env` get a copy of the model compiled
    for the first env of their XML file instead of parsing and compiling it again (1.9 ms
    against 0.4 ms a Walker2d; the evaluator builds 32 envs per job). A copy holds the same
    compiled arrays, so the envs step exactly as freshly built ones (tests/test_envs.py)."""
    import mujoco

    original = mujoco.MjModel.from_xml_path
    compiled: dict = {}

    def from_xml_path(path, *args, **kwargs):
        if args or kwargs:  # assets or a VFS: not ours to cache
            return original(path, *args, **kwargs)
        if path not in compiled:
            compiled[path] = original(path)
        return copy.deepcopy(compiled[path])

    mujoco.MjModel.from_xml_path = staticmethod(from_xml_path)
    try:
        yield
    finally:
        mujoco.MjModel.from_xml_path = original


def make_base_env(env_cfg: Any, **overrides) -> gym.Env:
    kwargs = dict(get(env_cfg, "make_kwargs", {}) or {})
    kwargs.update(overrides)
    try:
        return gym.make(
            get(env_cfg, "gym_id"),
            max_episode_steps=int(get(env_cfg, "max_episode_steps", 1000)),
            **kwargs,
        )
    except gym.error.Error as e:
        raise EpistrapError(f"env.gym_id={get(env_cfg, 'gym_id')!r}: {e}") from None


def wrap_stressor(
    base: gym.Env, stressor_cfg: Any, env_cfg: Any, condition: str | None = None
) -> gym.Env:
    """PrivilegedChannel over ``base``, then the halves ``condition`` selects (None = the
    stressor's own ``condition``). No validation: ``make_env`` validates before calling it."""
    onset = int(get(stressor_cfg, "onset", 0)) if stressor_cfg is not None else 0
    env = S.PrivilegedChannel(base, onset)
    if stressor_cfg is None:
        return env
    obs_on, dyn_on = condition_halves(condition or get(stressor_cfg, "condition", "C4"))
    # inside out: dynamics wrappers first, so observation faults act on the true next state
    for h, (half, on) in enumerate((("dynamics", dyn_on), ("observation", obs_on))):
        for i, (key, entry, p) in enumerate(_items(stressor_cfg, half) if on else ()):
            env = entry.wrap(env, p, env_cfg, onset)
            _attach_schedule(env, make_schedule(get(p, "schedule"), onset, 2 * i + h), key)
    return env


def _attach_schedule(env: gym.Env, schedule: Any, key: str) -> None:
    """Give a stressor wrapper its schedule (the step schedule is every wrapper's default); the
    stream (place in its half) is the same in every condition, so paired episodes match."""
    if schedule.kind == "step":
        return
    if not isinstance(env, S._Clocked):
        raise EpistrapError(
            f"{key}.schedule.kind={schedule.kind!r}: the wrapper {type(env).__name__} does not "
            "read a schedule (subclass epistrap.envs.clock._Clocked and read self.level)"
        )
    env.schedule = schedule


def make_env(
    env_cfg: Any, stressor_cfg: Any = None, condition: str | None = None, **make_kwargs
) -> gym.Env:
    """Build the env for one condition. ``condition`` None = the stressor's own ``condition``
    field (train); no stressor = C1."""
    env = make_base_env(env_cfg, **make_kwargs)
    validate_stressor(stressor_cfg, env_cfg, env.observation_space.shape[0], env.unwrapped.model)
    return wrap_stressor(env, stressor_cfg, env_cfg, condition)


def stressor_summary(stressor_cfg: Any, env_cfg: Any, obs_dim: int, condition: str) -> dict:
    """What κ's σ_s needs to know of a condition: masked dims and action delay in force after
    onset (paper Eq. sigma_s), from each registry entry's descriptor."""
    obs_on, dyn_on = condition_halves(condition)
    masked: list[int] = []
    delay = 0
    for half, on in (("observation", obs_on), ("dynamics", dyn_on)):
        for _, entry, p in _items(stressor_cfg, half) if on and stressor_cfg is not None else ():
            masked += entry.masked_dims(p, env_cfg)
            delay += entry.delay_steps(p)
    return {"masked_dims": sorted(set(masked)), "delay_steps": delay, "obs_dim": obs_dim}
