"""Planning of ``epistrap multirun`` (parent process, before Hydra starts; see
:mod:`epistrap.sweep`)."""

from __future__ import annotations

import itertools
import re
from collections import OrderedDict
from dataclasses import dataclass, field

from epistrap.paths import conf_dir
from epistrap.sweep.jobs import _SAFE_VALUE, DEFAULT_SWEEP, one_line
from epistrap.utils import EpistrapError

# ------------------------------------------------------------------------ planning


@dataclass
class Plan:
    """What ``epistrap multirun`` hands to Hydra."""

    sweep: str
    args: list[str]  # argv of `epistrap evaluate`, --multirun first
    sweep_dir: str
    total: int | None  # None: a sweeper other than Hydra's basic one
    axes: OrderedDict[str, int] = field(default_factory=OrderedDict)  # swept key -> #values
    launcher: str = ""


def sweep_options() -> list[str]:
    return sorted(p.stem for p in (conf_dir() / "sweep").glob("*.yaml"))


def _quote(value: str) -> str:
    if _SAFE_VALUE.match(value):
        return value
    return "'" + value.replace("\\", "\\\\").replace("'", "\\'") + "'"


def _split_sweep_arg(argv: list[str]) -> tuple:
    name, rest = None, []
    for a in argv:
        m = re.match(r"^\+{0,2}sweep=(.*)$", a)
        if m:
            name = m.group(1)
        else:
            rest.append(a)
    name = name or DEFAULT_SWEEP
    if name not in sweep_options():
        raise EpistrapError(
            f"sweep={name!r}: unknown sweep (available: {', '.join(sweep_options())})"
        )
    return name, rest


def _hydra_message(e: BaseException) -> str:
    """Hydra's composition error in one line (its cause included, the search path left out)."""
    text = str(e).split("Config search path")[0]
    cause = e.__cause__ or e.__context__
    if cause is not None and str(cause).strip() and str(cause).strip() not in text:
        text += "\n" + str(cause).strip().splitlines()[0]
    return one_line(text, join=True).replace(":;", ":")


def job_overrides(overrides) -> list[list[str]]:
    """Every job's override lines: the cartesian product of the swept values, first override
    slowest, as Hydra's basic sweeper orders its jobs (``key=v1,v2`` is two jobs)."""
    lists = []
    for o in overrides:
        key = o.get_key_element()
        if o.is_sweep_override():
            lists.append([f"{key}={v}" for v in o.sweep_string_iterator()])
        else:
            lists.append([f"{key}={o.get_value_element_as_str()}"])
    return [list(x) for x in itertools.product(*lists)]


def _parse_user(argv: list[str]) -> tuple[str, list]:
    """(sweep name, parsed overrides) of ``epistrap multirun ARGV``; one-line errors."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    from epistrap.hydra_app import check_group_values

    name, user = _split_sweep_arg(argv)
    user = [a for a in user if a not in ("--multirun", "-m")]
    flags = [a for a in user if a.startswith("-")]
    if flags:
        raise EpistrapError(
            f"unknown option {flags[0]!r} (multirun takes Hydra overrides; see --help)"
        )
    try:
        parsed = OverridesParser.create().parse_overrides(user)
    except HydraException as e:
        raise EpistrapError(f"bad override: {one_line(str(e))}") from None
    check_group_values(parsed)
    return name, parsed


def _settings(cfg) -> tuple[str, str, str, dict]:
    """(sweep dir, sweeper target, launcher choice, sweeper params) of a composed config."""
    from omegaconf import OmegaConf

    sweep_dir = str(OmegaConf.select(cfg, "hydra.sweep.dir"))
    sweeper = str(OmegaConf.select(cfg, "hydra.sweeper._target_") or "")
    choices = OmegaConf.select(cfg, "hydra.runtime.choices")
    launcher = str(choices["hydra/launcher"]) if choices is not None else ""
    node = OmegaConf.select(cfg, "hydra.sweeper.params")
    params = OmegaConf.to_container(node, resolve=True) if node is not None else {}
    return sweep_dir, sweeper, launcher, {str(k): str(v) for k, v in (params or {}).items()}


def _task_grid(name: str, params: dict, parsed) -> list[str]:
    """The sweep's params in their order, each replaced by a command-line override of the same
    key (keeping the sweep's ``+`` prefix), then ``+sweep=NAME``, then the other overrides."""
    grid: OrderedDict[str, str] = OrderedDict()  # bare key -> override line
    for k, v in params.items():
        grid[k.lstrip("+~")] = f"{k}={v}"
    grid["sweep"] = f"+sweep={name}"
    for o in parsed:
        if o.is_hydra_override():
            continue
        k = o.get_key_element()
        bare, line = k.lstrip("+~"), o.input_line
        prev = grid.get(bare)
        if prev is not None and not o.is_delete():  # keep the sweep's prefix (+group)
            line = prev.split("=", 1)[0] + line[len(k) :]
        grid[bare] = line
    return list(grid.values())


def _check_one_agent_key(cfg) -> None:
    """Both agent keys in a sweep would fail every job the same way: say so before any runs."""
    source, ckpt = cfg.get("agent_source"), cfg.get("checkpoint")
    if source is not None and ckpt is not None:
        raise EpistrapError(
            f"agent_source={source} and checkpoint={ckpt}: give one of them (one axis for "
            "several kinds: agent_source=checkpoint:NAME,sb3:MODEL.zip,...)"
        )


def plan(argv: list[str]) -> Plan:
    """Resolve the sweep name, sweep dir, grid and job count for ``epistrap multirun ARGV``.

    The grid goes to Hydra on the command line (:func:`_task_grid`), because Hydra composes the
    multirun's own config from the command line only: ``stressor.onset=20`` needs the
    ``+stressor`` of the sweep there. The first job's config is composed here so a typo fails
    in one line before anything starts."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    from epistrap.config import register_configs

    name, parsed = _parse_user(argv)
    hydra_ovs = [o for o in parsed if o.is_hydra_override() and o.key_or_group != "hydra.sweep.dir"]
    hydra_plain = [
        o.input_line for o in parsed if o.is_hydra_override() and not o.is_sweep_override()
    ]
    register_configs()
    GlobalHydra.instance().clear()
    jobs: list[list[str]] = []
    try:
        with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
            cfg = compose("evaluate", [f"+sweep={name}", *hydra_plain], return_hydra_config=True)
            sweep_dir, sweeper, launcher, params = _settings(cfg)
            task = _task_grid(name, params, parsed)
            loader = GlobalHydra.instance().config_loader()
            overrides = OverridesParser.create(config_loader=loader).parse_overrides(task)
            jobs = job_overrides(overrides)
            axes: OrderedDict[str, int] = OrderedDict(
                (o.get_key_element(), len(list(o.sweep_string_iterator())))
                for o in overrides
                if o.is_sweep_override()
            )
            total = len(jobs) if sweeper.endswith("BasicSweeper") else None
            if jobs:
                first = compose("evaluate", [*jobs[0], *hydra_plain])
                _check_one_agent_key(first)
    except HydraException as e:
        if jobs:  # a typo'd key: the line `epistrap evaluate` gives (closest valid keys)
            from epistrap.hydra_app import check_override_keys

            GlobalHydra.instance().clear()
            check_override_keys("evaluate", [*jobs[0], *hydra_plain])
        raise EpistrapError(_hydra_message(e)) from None
    except Exception as e:  # OmegaConf asserts on some bad overrides (a key under a null node)
        raise EpistrapError(f"cannot compose the first job's config: {one_line(e)}") from None
    finally:
        GlobalHydra.instance().clear()
    args = [
        "--multirun",
        *task,
        *[o.input_line for o in hydra_ovs],
        f"hydra.sweep.dir={_quote(sweep_dir)}",
    ]
    axes = OrderedDict((k, n) for k, n in axes.items() if n > 1)
    return Plan(name, args, sweep_dir, total, axes, launcher)
