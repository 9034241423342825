"""A TorchRL policy module saved with ``torch.save(module, PATH)`` as a protocol agent
(``agent_source=torchrl:PATH``).

The module reads ``"observation"`` (and, if it wants, ``"is_init"``) and writes ``"action"``;
it runs in :class:`~epistrap.policy.runner.PolicyRunner`, the engine that runs epistrap's own
actors, so a recurrent module (``LSTMModule`` / ``GRUModule`` or any module whose
``make_tensordict_primer()`` names its state) gets its state from its primers, zeroed where
``is_init`` is set, read back from ``("next", key)``, and is the agent's ``memory()``. The
module's own observation normaliser, if any, must be inside it (as epistrap's is). Sampled
actions (``deterministic=false``) come from torch's global RNG, not per-env paired noise.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from epistrap.policy.adapters.checkpoint import RunnerAgent
from epistrap.policy.protocol import EnvInfo, LoadedAgent, shape_error
from epistrap.utils import EpistrapError


def _keys(keys) -> set:
    return {k if isinstance(k, str) else tuple(k) for k in keys}


def _expected_obs(module) -> tuple | str:
    """The input width of the module's first linear layer, where it has one (for messages)."""
    import torch

    for m in module.modules():
        if isinstance(m, torch.nn.Linear):
            return (int(m.in_features),)
    return "?"


def check_module(module, who: str) -> None:
    """A TensorDict module that reads ``observation`` (+ is_init, its state), writes action."""
    from epistrap.policy.runner import recurrent_state_spec

    if not all(hasattr(module, a) for a in ("in_keys", "out_keys", "forward")):
        raise EpistrapError(
            f"{who}: holds a {type(module).__name__}, not a TorchRL TensorDict module"
        )
    ins, outs = _keys(module.in_keys), _keys(module.out_keys)
    state = _keys(recurrent_state_spec(module).keys(True, True))
    extra = sorted(map(str, ins - {"observation", "is_init"} - state))
    if "observation" not in ins or extra:
        raise EpistrapError(
            f"{who}: the module reads {sorted(map(str, ins))}; expected 'observation' "
            f"(+ 'is_init' and its recurrent state{'' if not extra else ', not ' + str(extra)})"
        )
    if "action" not in outs:
        raise EpistrapError(f"{who}: the module writes {sorted(map(str, outs))}, not 'action'")


def dry_run(agent: RunnerAgent, module, env: EnvInfo, who: str) -> None:
    """One step on a zero observation: a module built for other spaces fails here, in one line."""
    agent.reset(1)
    try:
        act = np.asarray(agent.act(np.zeros((1, *env.obs_shape), dtype=np.float32)))
    except Exception as e:  # noqa: BLE001 - whatever the module raises on a wrong width
        first = (str(e).strip().splitlines() or [type(e).__name__])[0][:160]
        raise EpistrapError(
            f"{who}: the module (observations {_expected_obs(module)}) fails on env "
            f"{env.gym_id}'s observations {env.obs_shape}: {first}"
        ) from None
    if act.shape != (1, *env.act_shape):
        raise shape_error(who, _expected_obs(module), act.shape[1:], env)


def load(rest: str, env: EnvInfo, deterministic: bool = True) -> LoadedAgent:
    """``rest`` of ``torchrl:PATH`` -> the agent, ``torchrl-<sha1 prefix>``."""
    import torch

    from epistrap.paths import file_sha1
    from epistrap.policy.runner import PolicyRunner

    path, who = Path(rest).expanduser(), f"agent_source=torchrl:{rest}"
    if not path.is_file():
        raise EpistrapError(f"{who}: no such file {path}")
    try:
        module = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as e:  # noqa: BLE001 - a foreign or damaged file
        raise EpistrapError(f"{who}: cannot load it with torch.load ({type(e).__name__})") from None
    check_module(module, who)
    module.eval()

    def make_runner(n, deterministic=True, seeds=None):
        return PolicyRunner(module, n, deterministic=deterministic)

    agent = RunnerAgent(make_runner, deterministic, paired=False)
    dry_run(agent, module, env, who)
    sha = file_sha1(path)
    return LoadedAgent(agent, f"torchrl-{sha[:8]}", f"torchrl:{sha}", f"torchrl:{path}")
