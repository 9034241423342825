"""Training targets and true θ from the privileged channel (paper Sec. 5.1: the belief is fit
to the θ the simulator knows; only training and the evaluator read it, never the belief).

Row ``t`` of an episode is o_t (with a_{t−1}). Its targets are:

- dynamics: the θ in force for the transition that produced o_t, i.e. ``info["privileged"]
  ["theta"]`` returned with o_t (dynamics wrappers report the θ of the step's action; row 0 has
  no transition and is nominal). With onset ``n`` the first shifted row is ``n + 1``;
- observation: the perturbation on o_t itself (``onset_active`` = t ≥ onset) and the dims it hides.

θ as a vector (``spec.components``): the action delay in steps, each scale as a ratio to the
env's nominal constant (:func:`nominal_of`). The dynamics kind of a row is the component that is
off nominal (nominal when none is; the first in spec order if several were).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from epistrap.belief.spec import HIDING_KINDS, BeliefSpec

_TOL = 1e-6


def nominal_of(env) -> dict:
    """The nominal MuJoCo constants the privileged θ is divided by: body masses by name,
    actuator gears, gravity (read from a freshly built, unperturbed env)."""
    import mujoco

    m = env.unwrapped.model
    masses = {
        mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, i): float(m.body_mass[i])
        for i in range(m.nbody)
    }
    return {
        "mass": {k: v for k, v in masses.items() if k},
        "gear": [float(g) for g in m.actuator_gear[:, 0]],
        "gravity": [float(g) for g in m.opt.gravity],
    }


def _ratio(values: Any, nominal: list[float]) -> float:
    """The ratio (to nominal) farthest from 1 of a list-valued θ entry (gear, gravity)."""
    v = np.atleast_1d(np.asarray(values, dtype=np.float64))
    n = np.asarray(nominal, dtype=np.float64)
    base = n if len(n) == len(v) else np.full(len(v), np.median(n))
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(base != 0, v / base, 1.0)
    return float(r[np.argmax(np.abs(np.log(np.abs(r) + 1e-12)))]) if len(r) else 1.0


def theta_vector(theta: dict, spec: BeliefSpec) -> np.ndarray:
    """``info["privileged"]["theta"]`` (one dict; empty = nominal) -> θ ``[K]`` in the units of
    ``spec.components``; entries the spec does not model are ignored."""
    out = np.array([0.0 if k == "action_delay" else 1.0 for k in spec.components])
    idx = {k: i for i, k in enumerate(spec.components)}
    nom = spec.nominal
    for key, value in (theta or {}).items():
        if key == "action_delay" and "action_delay" in idx:
            out[idx["action_delay"]] = float(value)
        elif key.startswith("mass_") and "mass" in idx:
            out[idx["mass"]] = float(value) / float(nom["mass"][key[len("mass_") :]])
        elif key == "friction_scale" and "friction" in idx:
            out[idx["friction"]] = float(value)
        elif key == "gear" and "gear" in idx:
            out[idx["gear"]] = _ratio(value, nom["gear"])
        elif key == "gravity" and "gravity" in idx:
            out[idx["gravity"]] = _ratio(value, nom["gravity"])
    return out


def kind_index(theta: np.ndarray, spec: BeliefSpec) -> np.ndarray:
    """θ ``[..., K]`` -> index into ``spec.dyn_kinds`` of the component off nominal (0: none)."""
    theta = np.asarray(theta, dtype=np.float64)
    off = np.zeros(theta.shape, dtype=bool)
    for j, k in enumerate(spec.components):
        x = theta[..., j]
        off[..., j] = (
            x > 0.5 if k == "action_delay" else np.abs(np.log(np.maximum(x, 1e-12))) > _TOL
        )
    first = np.argmax(off, axis=-1)
    return np.where(off.any(-1), first + 1, 0)


def observation_targets(privileged: dict, spec: BeliefSpec) -> tuple[int, np.ndarray]:
    """(index into ``spec.obs_kinds``, hidden dims bool ``[obs_dim]``) of o_t. A mask of 0 dims
    hides nothing (o_t is nominal); ``drop`` hides the dims dropped at this very step."""
    hidden = np.zeros(spec.obs_dim, dtype=bool)
    if not privileged.get("onset_active", False):
        return 0, hidden
    kind = 0
    for name, truth in (privileged.get("observation") or {}).items():
        if name not in spec.obs_kinds or (isinstance(truth, dict) and not truth.get("active", 1)):
            continue  # an unknown kind, or an intermittent fault in its off phase
        key = HIDING_KINDS.get(name)
        dims = [int(d) for d in truth.get(key, [])] if key and isinstance(truth, dict) else []
        if name == "mask" and not dims:
            continue
        hidden[dims] = True
        kind = spec.obs_kinds.index(name)
    return kind, hidden


def row_targets(privileged: dict, spec: BeliefSpec, first: bool) -> dict[str, Any]:
    """All targets of one row from its ``info["privileged"]`` (``first``: row 0, dynamics
    nominal whatever the wrappers report at reset)."""
    theta = theta_vector({} if first else privileged.get("theta") or {}, spec)
    obs_kind, hidden = observation_targets(privileged, spec)
    return {"theta": theta, "obs_kind": obs_kind, "hidden": hidden}


def targets_from_theta(theta: np.ndarray, spec: BeliefSpec) -> dict[str, np.ndarray]:
    """θ rows ``[S, K]`` -> the dynamics targets the heads are fit to: ``dyn`` (kind index),
    ``delay`` (1..K, 0 when the kind is not action_delay), ``log_scale`` (of the row's scale
    kind, 0 otherwise)."""
    theta = np.asarray(theta, dtype=np.float64).reshape(-1, len(spec.components))
    dyn = kind_index(theta, spec)
    delay = np.zeros(len(theta), dtype=np.int64)
    log_scale = np.zeros(len(theta), dtype=np.float32)
    for j, k in enumerate(spec.components):
        rows = dyn == j + 1
        if k == "action_delay":
            delay[rows] = np.clip(np.rint(theta[rows, j]), 1, max(spec.max_delay, 1))
        else:
            log_scale[rows] = np.log(theta[rows, j])
    return {"dyn": dyn, "delay": delay, "log_scale": log_scale}
