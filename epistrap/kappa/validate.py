"""``kappa`` config checks: a :class:`~epistrap.config.KappaConfig` from whatever Hydra composed,
each bad value a one-line :class:`~epistrap.utils.EpistrapError` naming it."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from epistrap.config import KappaConfig
from epistrap.kappa.formulas import MSE_DIMS, NOISE_FLOORS, SIGMA_THETA_VARIANTS, STANDARDISE
from epistrap.kappa.registry import estimator_names
from epistrap.utils import EpistrapError


def as_kappa_config(cfg: Any) -> KappaConfig:
    """A KappaConfig from itself, a dict or an OmegaConf node (Hydra's composed ``cfg.kappa``)."""
    if isinstance(cfg, KappaConfig):
        return cfg
    try:
        from omegaconf import OmegaConf

        if OmegaConf.is_config(cfg):
            cfg = OmegaConf.to_container(cfg, resolve=True)
    except ImportError:  # pragma: no cover - omegaconf is a dependency
        pass
    if not isinstance(cfg, Mapping):
        raise EpistrapError(f"kappa config must be a mapping, got {type(cfg).__name__}")
    known = {f.name for f in dataclasses.fields(KappaConfig)}
    unknown = [k for k in cfg if k not in known and not str(k).startswith("_")]
    if unknown:
        raise EpistrapError(f"unknown kappa config key {unknown[0]!r}")
    return KappaConfig(**{k: v for k, v in cfg.items() if k in known})


def validate_kappa_config(cfg: Any) -> KappaConfig:
    """Value checks a type cannot express; raises EpistrapError naming the bad value."""
    cfg = as_kappa_config(cfg)
    checks = [
        (
            cfg.name in estimator_names(),
            f"kappa.name must be one of {'|'.join(estimator_names())}, got {cfg.name!r}",
        ),
        (cfg.members >= 1, f"kappa.members (ensemble size M) must be >= 1, got {cfg.members}"),
        (cfg.hidden >= 1, f"kappa.hidden must be >= 1, got {cfg.hidden}"),
        (cfg.t_pre >= 3, f"kappa.t_pre must be >= 3 (acc_t needs two past steps), got {cfg.t_pre}"),
        (cfg.clip_c > 0, f"kappa.clip_c (clip ceiling C) must be > 0, got {cfg.clip_c}"),
        (cfg.c_tau >= 0, f"kappa.c_tau must be >= 0, got {cfg.c_tau}"),
        (
            cfg.sigma_theta in SIGMA_THETA_VARIANTS,
            f"kappa.sigma_theta must be one of {'|'.join(SIGMA_THETA_VARIANTS)}, "
            f"got {cfg.sigma_theta!r}",
        ),
        (
            cfg.mse_dims in MSE_DIMS,
            f"kappa.mse_dims must be one of {'|'.join(MSE_DIMS)}, got {cfg.mse_dims!r}",
        ),
        (
            cfg.noise_floor in NOISE_FLOORS,
            f"kappa.noise_floor must be one of {'|'.join(NOISE_FLOORS)}, got {cfg.noise_floor!r}",
        ),
        (0 < cfg.holdout_frac < 1, f"kappa.holdout_frac must be in (0, 1), got {cfg.holdout_frac}"),
        (
            cfg.standardise in STANDARDISE,
            f"kappa.standardise must be one of {'|'.join(STANDARDISE)}, got {cfg.standardise!r}",
        ),
        (cfg.epochs >= 1, f"kappa.epochs must be >= 1, got {cfg.epochs}"),
        (cfg.lr > 0, f"kappa.lr must be > 0, got {cfg.lr}"),
        (cfg.batch_size >= 1, f"kappa.batch_size must be >= 1, got {cfg.batch_size}"),
        (cfg.online_lr > 0, f"kappa.online_lr must be > 0, got {cfg.online_lr}"),
        (cfg.online_steps >= 0, f"kappa.online_steps must be >= 0, got {cfg.online_steps}"),
        (cfg.online_buffer >= 1, f"kappa.online_buffer must be >= 1, got {cfg.online_buffer}"),
        (
            0 < cfg.online_mask_prob <= 1,
            f"kappa.online_mask_prob must be in (0, 1], got {cfg.online_mask_prob}",
        ),
    ]
    for ok, msg in checks:
        if not ok:
            raise EpistrapError(msg)
    return cfg
