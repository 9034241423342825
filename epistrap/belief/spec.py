"""What the belief is a belief over (paper Sec. 5.2, structural priors): θ factorised per
perturbation kind of the registry (``epistrap/envs/perturbations.py``).

- a categorical over the dynamics kinds ``nominal`` + the prior's dynamics kinds (the
  ``randomize`` draws put at most one dynamics kind on per episode, ``StressorSampler._pick``);
- per scale kind (mass, friction, gear, ...) a Gaussian, or a small Gaussian mixture, on the
  log-scale, *given* that kind;
- for ``action_delay`` a categorical over 1..K steps, given that kind;
- a categorical over the observation kinds ``none`` + the prior's observation kinds;
- per observation dim the probability that the sensor is hidden (masked, or dropped at this
  step when the prior draws ``drop``).

:class:`BeliefSpec` names all of it; it is stored in every belief checkpoint, so the heads, the
targets and the posterior's columns are rebuilt from the checkpoint alone. θ *components* (the
units of :mod:`epistrap.belief.metrics`): one per non-nominal dynamics kind, the delay in steps
(nominal 0) and each scale as a ratio to nominal (nominal 1).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from epistrap.utils import EpistrapError

#: the heads a belief may have; ``dyn_kind`` is required
HEADS = ("dyn_kind", "delay", "scale", "obs_kind", "hidden")
#: observation kinds whose hidden dims the privileged channel names (kind -> its key there);
#: ``stuck`` reports no dims, so it only enters the observation-kind categorical
HIDING_KINDS = {"mask": "masked_dims", "drop": "dropped_dims"}
NOMINAL, NO_OBS = "nominal", "none"


@dataclass(frozen=True)
class BeliefSpec:
    """Sizes and kind names of one belief (see the module docstring)."""

    obs_dim: int
    act_dim: int
    env_id: str
    dyn_kinds: tuple[str, ...] = (NOMINAL,)
    obs_kinds: tuple[str, ...] = (NO_OBS,)
    max_delay: int = 0
    heads: tuple[str, ...] = HEADS
    #: nominal MuJoCo constants θ is measured against (:func:`epistrap.belief.targets.nominal_of`)
    nominal: dict = field(default_factory=dict)

    @property
    def components(self) -> tuple[str, ...]:
        """θ components, in the order of every ``[N, K]`` θ array."""
        return self.dyn_kinds[1:]

    @property
    def scale_kinds(self) -> tuple[str, ...]:
        return tuple(k for k in self.components if k != "action_delay")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> BeliefSpec:
        d = dict(d)
        for k in ("dyn_kinds", "obs_kinds", "heads"):
            d[k] = tuple(d[k])
        return cls(**d)


def check_heads(heads: Any) -> tuple[str, ...]:
    """``belief.heads`` -> a tuple; a one-line error for an unknown name or a missing dyn_kind."""
    heads = tuple(str(h) for h in heads)
    for h in heads:
        if h not in HEADS:
            raise EpistrapError(
                f"belief.heads contains {h!r}: unknown head (one of {', '.join(HEADS)})"
            )
    if "dyn_kind" not in heads:
        raise EpistrapError(
            "belief.heads: 'dyn_kind' is required (the categorical over dynamics kinds)"
        )
    return heads


def _dynamics_kind(kind: str, key: str) -> None:
    from epistrap.envs.perturbations import PERTURBATIONS, _Scale, kinds

    entry = PERTURBATIONS.get(kind)
    if entry is None or entry.half != "dynamics":
        raise EpistrapError(
            f"{key}.kind={kind!r}: unknown dynamics kind (one of {', '.join(kinds('dynamics'))})"
        )
    if kind != "action_delay" and not (isinstance(entry, _Scale) and entry.positive):
        raise EpistrapError(
            f"{key}.kind={kind!r}: the belief models action_delay and positive scales only "
            "(a log-scale head)"
        )


def _observation_kind(kind: str, key: str) -> None:
    from epistrap.envs.perturbations import PERTURBATIONS, kinds

    entry = PERTURBATIONS.get(kind)
    if entry is None or entry.half != "observation":
        raise EpistrapError(
            f"{key}.kind={kind!r}: unknown observation kind "
            f"(one of {', '.join(kinds('observation'))})"
        )


def _max_delay(prior: Any) -> int:
    from epistrap.utils.config import get

    k = 0
    for c in get(prior, "dynamics") or []:
        if get(c, "kind") == "action_delay":
            rng = (get(c, "ranges") or {}).get("steps")
            k = max(k, int(rng[1]) if rng is not None else int(get(c, "steps", 1) or 1))
    return k


def _check_head_cover(spec: BeliefSpec) -> None:
    need = {
        "delay": "action_delay" in spec.dyn_kinds,
        "scale": bool(spec.scale_kinds),
        "obs_kind": len(spec.obs_kinds) > 1,
    }
    for head, needed in need.items():
        if needed and head not in spec.heads:
            raise EpistrapError(f"belief.heads lacks {head!r}, which the prior's kinds need")


def spec_from_prior(
    prior: Any, env_cfg: Any, obs_dim: int, act_dim: int, heads: Any, nominal: dict
) -> BeliefSpec:
    """The spec of a belief trained under the randomize distribution ``prior`` (its p(θ), paper
    Sec. 5.3): one-line errors for kinds the registry or the belief does not know."""
    from epistrap.utils.config import get

    dyn, obs = [NOMINAL], [NO_OBS]
    for half, names, check in (
        ("dynamics", dyn, _dynamics_kind),
        ("observation", obs, _observation_kind),
    ):
        for i, c in enumerate(get(prior, half) or []):
            kind = str(get(c, "kind"))
            check(kind, f"belief.prior.{half}.{i}")
            if kind not in names:
                names.append(kind)
    if "action_delay" in dyn and _max_delay(prior) < 1:
        raise EpistrapError("belief.prior: action_delay needs steps >= 1 (0 steps is nominal)")
    spec = BeliefSpec(
        obs_dim=int(obs_dim),
        act_dim=int(act_dim),
        env_id=str(get(env_cfg, "gym_id")),
        dyn_kinds=tuple(dyn),
        obs_kinds=tuple(obs),
        max_delay=_max_delay(prior),
        heads=check_heads(heads),
        nominal=dict(nominal),
    )
    _check_head_cover(spec)
    return spec
