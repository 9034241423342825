"""``epistrap train-belief [overrides]``: the Hydra app around
:func:`epistrap.rl.belief_train.train_belief` (docs/belief.md). Also runnable as
``python -m epistrap.commands.train_belief [overrides]``."""

from __future__ import annotations

import sys

from epistrap.hydra_app import run_hydra


def task(cfg, run_dir):
    import warnings

    warnings.filterwarnings("ignore")
    from epistrap.rl.belief_train import train_belief

    s = train_belief(cfg, run_dir)
    shipped = f", shipped to {s['shipped']}" if s.get("shipped") else ""
    print(
        f"epistrap train-belief: {s['rows']} rows in {s['episodes']} episodes, {s['updates']} "
        f"updates, val NLL {s['val_nll']:.3f}, kind accuracy {s['val_kind_acc']:.3f} "
        f"({s['wall_s']:.0f} s of fitting) -> {run_dir}{shipped}"
    )


def main(argv):
    run_hydra("train_belief", task, argv)


if __name__ == "__main__":
    main(sys.argv[1:])
