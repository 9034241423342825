"""epistrap: compound uncertainty (partial observability x dynamics shift) for RL agents.

Implements *Breaking the Epistemic Trap*: stressor-wrapped MuJoCo envs (C1-C4), LSTM-PPO on
TorchRL, the Compound Uncertainty Coefficient kappa, regimes, sweeps and interaction analysis.
"""

__version__ = "0.1.0"
