"""Reading config-like values of any shape (mapping, dataclass, DictConfig)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


def get(cfg: Any, key: str, default: Any = None) -> Any:
    """``cfg[key]`` for a mapping, dataclass or DictConfig; ``default`` when absent or cfg is None.

    Perturbations are often plain dicts that omit fields on purpose: a randomised draw carries
    only its kind, fixed fields and sampled parameters (RandomPerturbationConfig has no n, std,
    steps or scale), ``gym.make("epistrap/...")`` reads the YAML without its schema, and plugin
    code builds them by hand; so readers pass the default that absence means."""
    if cfg is None:
        return default
    if isinstance(cfg, Mapping):
        return cfg.get(key, default)
    return getattr(cfg, key, default)
