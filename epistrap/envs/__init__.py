"""Stressor-wrapped MuJoCo envs (plain gymnasium): perturbation registry, ``make_env``, ids."""

from epistrap.envs.make import (
    CONDITIONS,
    condition_halves,
    configuration_id,
    describe_half,
    half_names,
    make_env,
    stressor_summary,
    validate_stressor,
)
from epistrap.envs.perturbations import PERTURBATIONS, Perturbation, register_perturbation
from epistrap.envs.registry import register_envs

register_envs()

__all__ = [
    "CONDITIONS",
    "PERTURBATIONS",
    "Perturbation",
    "condition_halves",
    "configuration_id",
    "describe_half",
    "half_names",
    "make_env",
    "register_perturbation",
    "stressor_summary",
    "validate_stressor",
]
