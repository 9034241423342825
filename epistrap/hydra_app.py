"""Hydra app plumbing shared by the Hydra commands (train, evaluate, calibrate, multirun).

A leaf of the command layer: it imports no command module, and every command module imports
it. :func:`run_hydra` runs a task ``task(cfg, run_dir)`` as a Hydra app over the packaged conf
tree; :func:`fail` is the one-line ``epistrap: error: ...`` exit every command uses.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn

from epistrap.paths import conf_dir
from epistrap.utils import EpistrapError

_VALUE_FLAGS = ("-cd", "--config-dir", "-cp", "--config-path", "-cn", "--config-name")
_INFO_FLAGS = ("--help", "-h", "--hydra-help", "--info", "-i", "--cfg", "-c")


def fail(msg: str, code: int = 2) -> NoReturn:
    print(f"epistrap: error: {msg}", file=sys.stderr)
    raise SystemExit(code)


def _extra_config_dirs(argv: list[str]) -> list[Path]:
    dirs = []
    for i, a in enumerate(argv):
        if a in ("-cd", "--config-dir") and i + 1 < len(argv):
            dirs.append(Path(argv[i + 1]))
        elif a.startswith("--config-dir="):
            dirs.append(Path(a.split("=", 1)[1]))
    return dirs


def check_group_values(overrides, roots: list[Path] | None = None) -> None:
    """Parsed Hydra overrides -> one-line error for an unknown group option (``+stressor=nope``,
    ``+observation=mask1,mask9``) before Hydra prints a page."""
    from hydra.core.override_parser.types import ChoiceSweep

    roots = roots or [conf_dir()]
    for ov in overrides:
        group = ov.key_or_group
        if ov.is_hydra_override() or not (roots[0] / group).is_dir() or ov.package:
            continue
        if ov.is_sweep_override() and isinstance(ov.value(), ChoiceSweep):
            values = [str(v) for v in ov.sweep_string_iterator()]
        elif not ov.is_sweep_override() and ov.value() is not None and not ov.is_delete():
            values = [ov.get_value_element_as_str()]
        else:
            continue
        options = sorted({p.stem for r in roots for p in (r / group).glob("*.yaml")})
        for v in values:
            if v not in options and v != "null":
                raise EpistrapError(
                    f"{group}={v!r}: unknown {group} (available: {', '.join(options)})"
                )


def check_group_overrides(argv: list[str]) -> None:
    """The command line of a Hydra command: its overrides (flags and their values left out)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    plain, skip = [], False
    for a in argv:
        if skip:
            skip = False
        elif a in _VALUE_FLAGS:
            skip = True
        elif not a.startswith("-"):
            plain.append(a)
    try:
        parsed = OverridesParser.create().parse_overrides(plain)
    except Exception:  # a malformed override: Hydra reports it in its own words
        return
    check_group_values(parsed, [conf_dir(), *_extra_config_dirs(argv)])


def run_hydra(config_name: str, task: Callable, argv: list[str]) -> None:
    """Run ``task(cfg, run_dir)`` as the Hydra app ``conf/<config_name>.yaml`` on ``argv``;
    an EpistrapError inside the task exits with its one line."""
    import hydra
    from hydra.core.hydra_config import HydraConfig

    from epistrap.config import register_configs

    register_configs()
    if not any(a in _INFO_FLAGS for a in argv):
        check_group_overrides(argv)

    @hydra.main(config_path=str(conf_dir()), config_name=config_name, version_base="1.3")
    def _main(cfg):
        try:
            return task(cfg, Path(HydraConfig.get().runtime.output_dir))
        except EpistrapError as e:
            fail(str(e), e.exit_code)

    sys.argv = [f"epistrap {config_name}", *argv]
    _main()
