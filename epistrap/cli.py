"""`epistrap` command line: train | evaluate | multirun | calibrate | analyze.

A dispatcher only: each command is ``epistrap.commands.<name>.main(argv)``. Hydra commands
(train, evaluate, calibrate, multirun) take Hydra overrides, e.g.
``epistrap train +stressor=combined agent.total_frames=20000 hydra.run.dir=DIR``; their
``--help`` is Hydra's, listing the config groups. The conf tree is found next to the package,
so the commands work from any working directory. Bad input exits non-zero with one line
``epistrap: error: ...``.
"""

from __future__ import annotations

import importlib
import sys
import textwrap

from epistrap.commands import COMMANDS
from epistrap.hydra_app import fail
from epistrap.utils import EpistrapError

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
        if cmd not in COMMANDS:
            fail(f"unknown command {cmd!r} (commands: {', '.join(COMMANDS)})")
        importlib.import_module(f"epistrap.commands.{cmd}").main(rest)
    except EpistrapError as e:
        fail(str(e), e.exit_code)
    except KeyboardInterrupt:
        fail("interrupted", 130)
    except BrokenPipeError:  # `epistrap ... --help | head`: the reader left, nothing to report
        sys.stderr.close()
        raise SystemExit(0) from None


if __name__ == "__main__":
    main()
