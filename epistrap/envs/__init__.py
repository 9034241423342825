"""Stressor-wrapped MuJoCo envs (plain gymnasium) and their registry."""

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
from epistrap.envs.registry import register_envs

register_envs()

__all__ = ["CONDITIONS", "condition_halves", "configuration_id", "describe_half", "half_names", "make_env", "stressor_summary", "validate_stressor"]
