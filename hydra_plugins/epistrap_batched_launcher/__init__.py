"""Hydra discovers launchers only under the ``hydra_plugins`` namespace: this package holds
epistrap's ``hydra/launcher=batched`` (the code is :mod:`epistrap.sweep.batched`)."""
