"""One registry entry per perturbation kind: its half, validation, canonical name, σ_s descriptor
and wrapper. ``make_env``, ``validate_stressor``, ``describe_half`` and ``stressor_summary`` only
look kinds up here, so a new kind is one class below (or in a user module) plus a YAML file:

    @register_perturbation
    class Wind(Perturbation):
        kind, half = "wind", "dynamics"
        def describe(self, p, env_cfg): return f"wind:{float(get(p, 'scale')):g}"
        def wrap(self, env, p, env_cfg, onset):
            return MyWindWrapper(env, float(get(p, "scale")), onset)

``p`` is one ``PerturbationConfig`` (a dataclass, DictConfig or plain dict): read it with
:func:`get`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from epistrap.envs import stressors as S
from epistrap.utils import EpistrapError
from epistrap.utils.config import get

HALVES = ("observation", "dynamics")


def joint_masked_dims(p: Any, env_cfg: Any) -> list[int]:
    """Dims a mask/stuck perturbation hides: explicit ``dims`` or the first ``n`` joint angles."""
    dims = list(get(p, "dims", []) or [])
    if dims:
        return [int(d) for d in dims]
    n = int(get(p, "n", 1))
    return [int(d) for d in list(get(env_cfg, "joint_angle_dims", []))[:n]]


class Perturbation:
    """Base class of a registry entry (stateless: one instance serves every config)."""

    kind: str = ""
    half: str = ""  # "observation" | "dynamics"

    def validate(
        self, p: Any, env_cfg: Any, key: str, obs_dim: int | None = None, model=None
    ) -> None:
        """Raise EpistrapError naming ``key.<field>`` for a value a type cannot check."""

    def describe(self, p: Any, env_cfg: Any) -> str:
        """Canonical short name, e.g. ``mask:1`` (used in configuration ids and tables)."""
        raise NotImplementedError

    def wrap(self, env: gym.Env, p: Any, env_cfg: Any, onset: int) -> gym.Env:
        raise NotImplementedError

    # σ_s descriptor (paper Eq. sigma_s): what the perturbation hides / delays once active
    def masked_dims(self, p: Any, env_cfg: Any) -> list[int]:
        return []

    def delay_steps(self, p: Any) -> int:
        return 0

    def observation_dims(self, p: Any, env_cfg: Any) -> list[int]:
        """Observation indices the perturbation touches (range-checked against the obs dim)."""
        return []


PERTURBATIONS: dict[str, Perturbation] = {}


def register_perturbation(cls: type) -> type:
    """Class decorator: add a :class:`Perturbation` subclass to the registry under ``cls.kind``."""
    if cls.half not in HALVES or not cls.kind:
        raise ValueError(f"perturbation {cls.__name__} needs a kind and half in {HALVES}")
    PERTURBATIONS[cls.kind] = cls()
    return cls


def kinds(half: str) -> list[str]:
    return [k for k, v in PERTURBATIONS.items() if v.half == half]


def lookup(p: Any, half: str, key: str) -> Perturbation:
    """The entry for ``p.kind`` in ``half``; a one-line error listing that half's kinds."""
    kind = get(p, "kind")
    entry = PERTURBATIONS.get(kind)
    if entry is None or entry.half != half:
        raise EpistrapError(
            f"{key}.kind={kind!r}: unknown {half} perturbation "
            f"(expected one of {', '.join(kinds(half))})"
        )
    return entry


def entry_of(p: Any) -> Perturbation:
    """The entry for ``p.kind`` in either half (for naming; :func:`lookup` also checks the half)."""
    entry = PERTURBATIONS.get(get(p, "kind"))
    if entry is None:
        raise EpistrapError(
            f"unknown perturbation kind {get(p, 'kind')!r} (known: {', '.join(PERTURBATIONS)})"
        )
    return entry


def _check(ok: bool, msg: str) -> None:
    if not ok:
        raise EpistrapError(msg)


# ------------------------------------------------------------------- observation half
class _Masking(Perturbation):
    half = "observation"

    def validate(self, p, env_cfg, key, obs_dim=None, model=None):
        n, n_joint = int(get(p, "n", 1)), len(list(get(env_cfg, "joint_angle_dims", [])))
        _check(
            bool(get(p, "dims")) or 0 <= n <= n_joint,
            f"{key}.n={n}: env {get(env_cfg, 'name')} has {n_joint} joint-angle dims",
        )

    def describe(self, p, env_cfg):
        dims = list(get(p, "dims", []) or [])
        return f"{self.kind}:{len(dims) if dims else int(get(p, 'n', 1))}"

    def masked_dims(self, p, env_cfg):
        return joint_masked_dims(p, env_cfg)

    observation_dims = masked_dims


@register_perturbation
class Mask(_Masking):
    kind = "mask"

    def wrap(self, env, p, env_cfg, onset):
        return S.MaskObservation(env, joint_masked_dims(p, env_cfg), onset)


@register_perturbation
class Stuck(_Masking):
    kind = "stuck"

    def wrap(self, env, p, env_cfg, onset):
        return S.StuckSensors(env, joint_masked_dims(p, env_cfg), onset)


class _ExplicitDims(Perturbation):
    half = "observation"

    def observation_dims(self, p, env_cfg):
        return [int(d) for d in get(p, "dims", []) or []]


@register_perturbation
class Noise(_ExplicitDims):
    """Noise hides no dim, so it adds nothing to σ_s (documented limitation of Eq. sigma_s)."""

    kind = "noise"

    def validate(self, p, env_cfg, key, obs_dim=None, model=None):
        _check(float(get(p, "std")) >= 0, f"{key}.std={get(p, 'std')}: noise std must be >= 0")

    def describe(self, p, env_cfg):
        return f"noise:{float(get(p, 'std')):g}"

    def wrap(self, env, p, env_cfg, onset):
        return S.GaussianNoise(env, float(get(p, "std")), self.observation_dims(p, env_cfg), onset)


@register_perturbation
class Drop(_ExplicitDims):
    kind = "drop"

    def validate(self, p, env_cfg, key, obs_dim=None, model=None):
        _check(
            0.0 <= float(get(p, "prob")) <= 1.0,
            f"{key}.prob={get(p, 'prob')}: probability must be in [0, 1]",
        )

    def describe(self, p, env_cfg):
        return f"drop:{float(get(p, 'prob')):g}"

    def wrap(self, env, p, env_cfg, onset):
        return S.DropSensors(env, float(get(p, "prob")), self.observation_dims(p, env_cfg), onset)


class _Delay(Perturbation):
    def validate(self, p, env_cfg, key, obs_dim=None, model=None):
        _check(
            int(get(p, "steps")) >= 0, f"{key}.steps={get(p, 'steps')}: delay must be >= 0 steps"
        )

    def describe(self, p, env_cfg):
        return f"{self.kind}:{int(get(p, 'steps'))}"


@register_perturbation
class ObsDelay(_Delay):
    kind, half = "obs_delay", "observation"

    def wrap(self, env, p, env_cfg, onset):
        return S.ObservationDelay(env, int(get(p, "steps")), onset)


# ---------------------------------------------------------------------- dynamics half
@register_perturbation
class ActionDelay(_Delay):
    kind, half = "action_delay", "dynamics"

    def wrap(self, env, p, env_cfg, onset):
        return S.ActionDelay(env, int(get(p, "steps")), onset)

    def delay_steps(self, p):
        return int(get(p, "steps"))


class _Scale(Perturbation):
    half = "dynamics"
    positive = True  # gravity may flip sign

    def validate(self, p, env_cfg, key, obs_dim=None, model=None):
        _check(
            not self.positive or float(get(p, "scale")) > 0,
            f"{key}.scale={get(p, 'scale')}: scale must be > 0",
        )

    def describe(self, p, env_cfg):
        return f"{self.kind}:{float(get(p, 'scale')):g}"


@register_perturbation
class Mass(_Scale):
    kind = "mass"

    def validate(self, p, env_cfg, key, obs_dim=None, model=None):
        super().validate(p, env_cfg, key, obs_dim, model)
        if model is not None:
            import mujoco

            body = get(p, "body") or get(env_cfg, "torso_body", "torso")
            _check(
                mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body) >= 0,
                f"{key}.body={body!r}: no such body in {get(env_cfg, 'gym_id')}",
            )

    def wrap(self, env, p, env_cfg, onset):
        body = get(p, "body") or get(env_cfg, "torso_body", "torso")
        return S.BodyMassScale(env, body, float(get(p, "scale")), onset)


@register_perturbation
class Friction(_Scale):
    kind = "friction"

    def wrap(self, env, p, env_cfg, onset):
        return S.FrictionScale(env, float(get(p, "scale")), onset)


@register_perturbation
class Gear(_Scale):
    kind = "gear"

    def validate(self, p, env_cfg, key, obs_dim=None, model=None):
        super().validate(p, env_cfg, key, obs_dim, model)
        for a in (get(p, "actuators", []) or []) if model is not None else []:
            _check(
                0 <= int(a) < model.nu,
                f"{key}.actuators contains {a}: env has {model.nu} actuators",
            )

    def wrap(self, env, p, env_cfg, onset):
        return S.GearScale(env, float(get(p, "scale")), list(get(p, "actuators", []) or []), onset)


@register_perturbation
class Gravity(_Scale):
    kind, positive = "gravity", False

    def wrap(self, env, p, env_cfg, onset):
        return S.GravityScale(env, float(get(p, "scale")), onset)
