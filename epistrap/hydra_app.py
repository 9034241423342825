"""Hydra app plumbing shared by the Hydra commands (train, evaluate, calibrate, multirun).

A leaf of the command layer: it imports no command module, and every command module imports
it. :func:`run_hydra` runs a task ``task(cfg, run_dir)`` as a Hydra app over the packaged conf
tree; :func:`fail` is the one-line ``epistrap: error: ...`` exit every command uses.
"""

from __future__ import annotations

import os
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
        options = sorted(  # nested groups (suite=graded/easy) by their path in the group
            {p.relative_to(r / group).with_suffix("").as_posix() for r in roots
             for p in (r / group).rglob("*.yaml")}
        )  # fmt: skip
        for v in values:
            if v not in options and v != "null":
                raise EpistrapError(
                    f"{group}={v!r}: unknown {group} (available: {', '.join(options)})"
                )


def check_group_overrides(argv: list[str]) -> None:
    """The command line of a Hydra command: its overrides (flags and their values left out)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    try:
        parsed = OverridesParser.create().parse_overrides(_plain_overrides(argv))
    except Exception:  # a malformed override: Hydra reports it in its own words
        return
    check_group_values(parsed, [conf_dir(), *_extra_config_dirs(argv)])


def _plain_overrides(argv: list[str]) -> list[str]:
    plain, skip = [], False
    for a in argv:
        if skip:
            skip = False
        elif a in _VALUE_FLAGS:
            skip = True
        elif not a.startswith("-"):
            plain.append(a)
    return plain


def _missing_key(cfg, key: str) -> str | None:
    """None if ``key`` (dotted) exists in ``cfg``; else a one-line message naming the first
    missing part and the closest keys beside it."""
    import difflib

    from omegaconf import DictConfig, ListConfig

    node, path = cfg, []
    for part in key.split("."):
        if isinstance(node, ListConfig) and part.lstrip("-").isdigit():
            node, path = None, [*path, part]  # list items: Hydra checks the index itself
            break
        if not isinstance(node, DictConfig) or part not in node:
            keys = [str(k) for k in node.keys()] if isinstance(node, DictConfig) else []
            close = difflib.get_close_matches(part, keys, n=3, cutoff=0.5)
            where = ".".join(path) or "the top level"
            hint = f"; closest: {', '.join(close)}" if close else ""
            return f"{key}: no key {part!r} at {where}{hint}"
        node, path = node[part], [*path, part]
    return None


def check_override_keys(config_name: str, argv: list[str]) -> None:
    """A typo'd key (``episode=3``) -> one line naming it and the closest valid keys, before
    Hydra prints its block. Composes the config with the group choices of ``argv`` (first
    value of a sweep) and looks every plain ``key=value`` up in it."""
    from hydra import compose, initialize_config_dir
    from hydra.core.override_parser.overrides_parser import OverridesParser

    if any(a in ("-cd", "--config-dir") or a.startswith("--config-dir=") for a in argv):
        return  # extra config dirs may define keys of their own
    try:
        parsed = OverridesParser.create().parse_overrides(_plain_overrides(argv))
    except Exception:  # a malformed override: Hydra reports it in its own words
        return
    groups, keys = [], []
    for ov in parsed:
        is_group = (conf_dir() / ov.key_or_group.split("@")[0]).is_dir()
        if is_group and not ov.is_delete():
            groups.append(ov)
        elif not (ov.is_hydra_override() or ov.is_add() or ov.is_force_add() or ov.is_delete()):
            keys.append(ov)
    if not keys:
        return
    first = [f"{'+' if ov.is_add() else ''}{ov.key_or_group}={_first_value(ov)}" for ov in groups]
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        try:
            cfg = compose(config_name=config_name, overrides=first)
        except Exception:  # Hydra's own message is the better one here
            return
    for ov in keys:
        msg = _missing_key(cfg, ov.key_or_group)
        if msg:
            raise EpistrapError(msg)


def _first_value(ov) -> str:
    if ov.is_sweep_override():
        return next(iter(ov.sweep_string_iterator()))
    return ov.get_value_element_as_str()


#: the overrides that name where a command writes (Hydra creates them, with a traceback when it
#: cannot)
OUTPUT_DIR_KEYS = ("hydra.run.dir", "hydra.sweep.dir")


def check_output_dirs(argv: list[str]) -> None:
    """An output dir given on the command line that cannot be created (or is a file) is one
    line naming it, before Hydra tries (the dir itself is left to Hydra to make)."""
    for arg in argv:
        key, sep, value = arg.partition("=")
        if not sep or key not in OUTPUT_DIR_KEYS or "${" in value:
            continue
        path = Path(value).expanduser()
        if path.exists() and not path.is_dir():
            raise EpistrapError(f"{key}={value}: exists and is not a directory")
        parent = next((q for q in [path, *path.parents] if q.exists()), None)
        if parent is None or not parent.is_dir() or not os.access(parent, os.W_OK):
            raise EpistrapError(f"{key}={value}: cannot be created ({parent} is not a "
                                "writable directory)")  # fmt: skip
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise EpistrapError(f"{key}={value}: cannot be created: {e.strerror}") from None


def run_hydra(config_name: str, task: Callable, argv: list[str]) -> None:
    """Run ``task(cfg, run_dir)`` as the Hydra app ``conf/<config_name>.yaml`` on ``argv``;
    an EpistrapError inside the task exits with its one line."""
    import hydra
    from hydra.core.hydra_config import HydraConfig

    from epistrap.config import register_configs

    register_configs()
    if not any(a in _INFO_FLAGS for a in argv):
        check_group_overrides(argv)
        check_override_keys(config_name, argv)
        check_output_dirs(argv)

    @hydra.main(config_path=str(conf_dir()), config_name=config_name, version_base="1.3")
    def _main(cfg):
        try:
            return task(cfg, Path(HydraConfig.get().runtime.output_dir))
        except EpistrapError as e:
            fail(str(e), e.exit_code)

    sys.argv = [f"epistrap {config_name}", *argv]
    _main()
