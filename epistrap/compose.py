"""Compose an epistrap config in code, as the command line would (scripts, tests, notebooks).

    from epistrap.compose import compose_config
    cfg = compose_config("train", ["agent=gru_ppo", "+stressor=combined"])

The structured schemas (:mod:`epistrap.config`) are registered once, on the first call; the conf
tree is :func:`epistrap.paths.conf_dir`, whatever the working directory.
"""

from __future__ import annotations

from collections.abc import Sequence

from omegaconf import DictConfig

_registered = False


def register_schemas() -> None:
    """Put the dataclass schemas in Hydra's ConfigStore (once per process)."""
    global _registered
    if not _registered:
        from epistrap.config import register_configs

        register_configs()
        _registered = True


def compose_config(
    config_name: str, overrides: Sequence[str] = (), *, return_hydra_config: bool = False
) -> DictConfig:
    """The config ``epistrap <config_name> OVERRIDES...`` would run with (``train``, ``evaluate``,
    ``calibrate``), without Hydra's run dir or logging. ``return_hydra_config`` keeps the
    ``hydra`` node (sweeper params, job overrides)."""
    from hydra import compose, initialize_config_dir

    from epistrap.paths import conf_dir

    register_schemas()
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        return compose(
            config_name=config_name,
            overrides=list(overrides),
            return_hydra_config=return_hydra_config,
        )
