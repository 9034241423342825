"""κ estimators by name (``kappa.name``), each a class registered with :func:`register_estimator`.

An estimator declares what it can do instead of being recognised by name elsewhere:

- ``has_online_part``: it keeps learning while it is stepped (``evaluate`` then gives every
  condition its own copy, so each adapts to its own dynamics; a frozen one is shared);
- ``gives_info_gain``: its ``step`` output has ``info_gain`` (written to ``trace.csv``).

Every estimator implements ``pretrain(obs_episodes, act_episodes)``, ``reset(n_envs)``,
``reset_env(i)``, ``step(...) -> {sigma_theta, sigma_s, kappa, ...}``, ``clone()``,
``summary() -> dict`` and ``state_dict()`` (with ``kind``). ``none`` is no estimator (None).
A new one is a module with ``@register_estimator class MyKappa(...)`` plus ``conf/kappa/NAME.yaml``.
This module imports no estimator, so estimators may import it without a circle;
``make_estimator`` (config -> estimator) lives in :mod:`epistrap.kappa.estimator`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from epistrap.utils import EpistrapError

ESTIMATORS: dict[str, type] = {}


def register_estimator(cls: type) -> type:
    """Class decorator: register ``cls`` under ``cls.kind``."""
    ESTIMATORS[cls.kind] = cls
    return cls


def estimator_names() -> tuple:
    # importing this module ran epistrap/kappa/__init__.py, which registers the built-in estimators
    return ("none", *ESTIMATORS)


def estimator_class(name: str) -> type:
    if name not in ESTIMATORS:
        raise EpistrapError(
            f"kappa.name must be one of {'|'.join(estimator_names())}, got {name!r}"
        )
    return ESTIMATORS[name]


def estimator_from_state_dict(sd: Mapping[str, Any]):
    """Rebuild whichever registered estimator wrote ``sd`` (its ``kind``)."""
    return estimator_class(sd.get("kind", "ensemble")).from_state_dict(sd)
