"""epistrap: compound uncertainty (partial observability x dynamics shift) for RL agents.

Implements *Breaking the Epistemic Trap*: stressor-wrapped MuJoCo envs (C1-C4), LSTM-PPO on
TorchRL, the Compound Uncertainty Coefficient kappa, regimes, sweeps and interaction analysis.
``import epistrap`` registers the gymnasium ids ``epistrap/<Env>-C<k>-v0`` (gymnasium only;
MuJoCo and torch load when they are used). Layout and data flow: ``docs/architecture.md``.
"""

#: the one version source: pyproject.toml reads it (``[tool.setuptools.dynamic]``) without
#: importing the package, so it stays a plain string literal
__version__ = "0.2.0"

from epistrap.gym_ids import register_envs as _register_envs

_register_envs()

#: the Python API (:mod:`epistrap.api`), imported on first use: ``import epistrap`` stays light
_API = {"evaluate_agent": "evaluate", "analyze_sweep": "analyze"}


def __getattr__(name: str):
    if name in _API:
        from epistrap import api

        return getattr(api, _API[name])
    raise AttributeError(f"module 'epistrap' has no attribute {name!r}")
