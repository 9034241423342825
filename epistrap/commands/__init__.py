"""One module per ``epistrap`` command, each with ``main(argv)``; :mod:`epistrap.cli` dispatches.

Command modules import :mod:`epistrap.hydra_app` (the Hydra plumbing) and the library they
drive; nothing imports a command module but the dispatcher (and ``multirun``, which runs the
``evaluate`` task), so the command layer has no import circle.
"""

#: command -> one-line description (``epistrap --help``)
COMMANDS = {
    "train": "train (LSTM-)PPO on an env with an optional stressor (Hydra overrides)",
    "evaluate": (
        "evaluate a checkpoint under C1-C4 of a stressor with kappa traced (Hydra overrides)"
    ),
    "multirun": "sweep evaluate over a grid of configurations (Hydra multirun; joblib or SLURM)",
    "calibrate": (
        "calibrate tau_low / tau_high from kappa under C1 and single stressors (paper App. B)"
    ),
    "analyze": "interaction-effect tables, statistics and plots from a sweep dir",
    "report": "report.html (one self-contained page) from an analysis dir; --screenshot checks it",
    "study": "run a declared study: train seeds, select, sweep, analyse (resumable; status)",
    "ship": "ship a training run as a named agent (--select: its checkpoint by validation seeds)",
    "train-belief": "train (and ship=true: ship) an amortised belief over theta (Hydra overrides)",
}


def _alias_hyphenated() -> None:
    """``epistrap train-belief`` -> :mod:`epistrap.commands.train_belief`: the dispatcher imports
    ``epistrap.commands.<command>`` as written, and a module name cannot hold a hyphen."""
    import sys

    from epistrap.commands import train_belief

    sys.modules[f"{__name__}.train-belief"] = train_belief


_alias_hyphenated()
