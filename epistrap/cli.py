"""`epistrap` command line: train | evaluate | multirun | calibrate | analyze.

Hydra commands (train, evaluate, calibrate, multirun) take Hydra overrides, e.g.
``epistrap train +stressor=combined agent.total_frames=20000 hydra.run.dir=DIR``; their
``--help`` is Hydra's, listing the config groups. The conf tree is found next to the package,
so the commands work from any working directory. Bad input exits non-zero with one line
``epistrap: error: ...``.
"""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path
from typing import NoReturn

from epistrap.paths import conf_dir
from epistrap.utils import EpistrapError

COMMANDS = {
    "train": "train (LSTM-)PPO on an env with an optional stressor (Hydra overrides)",
    "evaluate": "evaluate a checkpoint under C1-C4 of a stressor with kappa traced (Hydra overrides)",
    "multirun": "sweep evaluate over a grid of configurations (Hydra multirun; joblib or SLURM)",
    "calibrate": "calibrate tau_low / tau_high from kappa under C1 and single stressors (paper App. B)",
    "analyze": "interaction-effect tables, statistics and plots from a sweep dir",
}

USAGE = textwrap.dedent(
    """\
    usage: epistrap COMMAND [ARGS...]

    epistrap: compound uncertainty (partial observability x dynamics shift) for RL agents.

    commands:
    {commands}

    Run `epistrap COMMAND --help` for a command's options (Hydra commands list their config
    groups). Examples:
      epistrap train +stressor=combined agent.total_frames=20000 hydra.run.dir=outputs/demo
      epistrap evaluate +stressor=combined
      epistrap analyze multirun/evaluate/<date>
    """
)


def _usage() -> str:
    width = max(map(len, COMMANDS))
    return USAGE.format(commands="\n".join(f"  {k:<{width}}  {v}" for k, v in COMMANDS.items()))


def fail(msg: str, code: int = 2) -> NoReturn:
    print(f"epistrap: error: {msg}", file=sys.stderr)
    raise SystemExit(code)


_VALUE_FLAGS = ("-cd", "--config-dir", "-cp", "--config-path", "-cn", "--config-name")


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
                raise EpistrapError(f"{group}={v!r}: unknown {group} (available: {', '.join(options)})")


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


def _hydra(config_name: str, task, argv: list[str]) -> None:
    import hydra
    from hydra.core.hydra_config import HydraConfig

    from epistrap.config import register_configs

    register_configs()
    if not any(a in ("--help", "-h", "--hydra-help", "--info", "-i", "--cfg", "-c") for a in argv):
        check_group_overrides(argv)

    @hydra.main(config_path=str(conf_dir()), config_name=config_name, version_base="1.3")
    def _main(cfg):
        try:
            return task(cfg, Path(HydraConfig.get().runtime.output_dir))
        except EpistrapError as e:
            fail(str(e), e.exit_code)

    sys.argv = [f"epistrap {config_name}", *argv]
    _main()


def _train(cfg, run_dir):
    import warnings

    warnings.filterwarnings("ignore")
    from epistrap.train import train

    summary = train(cfg, run_dir)
    print(f"epistrap train: {summary['frames']} frames, {summary['fps_this_run']:.0f} frames/s -> {run_dir}")




def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(_usage())
        raise SystemExit(0 if argv else 2)
    if argv[0] in ("-V", "--version"):
        from epistrap import __version__

        print(f"epistrap {__version__}")
        return
    cmd, rest = argv[0], argv[1:]
    try:
        if cmd == "train":
            _hydra("train", _train, rest)
        elif cmd == "evaluate":
            from epistrap.commands import run_evaluate

            _hydra("evaluate", run_evaluate, rest)
        elif cmd == "calibrate":
            from epistrap.calibrate import run_calibrate

            _hydra("calibrate", run_calibrate, rest)
        elif cmd == "multirun":
            from epistrap.commands import multirun

            multirun(rest)
        elif cmd == "analyze":
            from epistrap.commands import analyze

            analyze(rest)
        else:
            fail(f"unknown command {cmd!r} (commands: {', '.join(COMMANDS)})")
    except EpistrapError as e:
        fail(str(e), e.exit_code)
    except KeyboardInterrupt:
        fail("interrupted", 130)
    except BrokenPipeError:  # `epistrap ... --help | head`: the reader left, nothing to report
        sys.stderr.close()
        raise SystemExit(0)


if __name__ == "__main__":
    main()
