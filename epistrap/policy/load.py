"""A trained policy as one artifact (issue #39): its actor, its config, the blocks it reads
after the observation (:class:`~epistrap.policy.inputs.InputSpec`) and its runner.

:func:`load_policy` reads ``checkpoint.pt``. A checkpoint written since #39 records its inputs
(``policy_inputs``: names, widths, belief, the env's observation width), so loading builds no
belief to learn a width; an older one has them derived from its agent config (the belief is
then loaded once for its width). Whether the runner is fed the true θ (the RMA teacher's
exact-θ upper bound, ``oracle_theta=true``) follows from those inputs, decided here only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch
from omegaconf import OmegaConf
from torchrl.data import Bounded

from epistrap.policy.checkpoint import load_checkpoint
from epistrap.policy.inputs import (
    INPUTS,
    SPEC_KEY,
    InputContext,
    InputSpec,
    belief_of,
    input_names,
)
from epistrap.policy.networks import Agent, build_agent, memory_of
from epistrap.policy.runner import PolicyRunner
from epistrap.utils import EpistrapError

#: marks the id of an agent evaluated with the true θ (never an agent of its own)
ORACLE_SUFFIX = "+oracle_theta"


@dataclass
class Policy:
    """A loaded checkpoint: ``actor`` (eval mode), ``agent_cfg``, the raw ``ckpt`` dict and the
    ``inputs`` it reads; :meth:`runner` steps it on N envs."""

    actor: torch.nn.Module
    agent_cfg: Any
    ckpt: dict
    inputs: InputSpec

    @property
    def reads_true_theta(self) -> bool:
        return self.inputs.privileged

    @property
    def input_width(self) -> int:
        """Columns after the env's observation."""
        return int(self.ckpt["obs_dim"]) - int(self.inputs.ctx.obs_dim)

    def runner(self, n_envs: int, deterministic: bool = True, seeds=None) -> PolicyRunner:
        return PolicyRunner(self.actor, n_envs, deterministic, seeds, inputs=self.inputs)


def _bounds(ckpt: dict, act_dim: int) -> tuple[torch.Tensor, torch.Tensor]:
    def one(key, fill):
        return torch.tensor(ckpt.get(key, [fill] * act_dim), dtype=torch.float32).reshape(-1)[
            -act_dim:
        ]

    return one("action_low", -1.0), one("action_high", 1.0)


def _check_oracle(path, teacher: bool, oracle_theta: bool) -> None:
    if teacher and not oracle_theta:
        raise EpistrapError(
            f"checkpoint {str(path)!r} reads the privileged θ (agent.belief_teacher, RMA phase "
            "1): fine-tune it onto the belief first (resume= it with experiment=belief_rma), "
            "or evaluate it as the exact-θ upper bound with oracle_theta=true"
        )
    if oracle_theta and not teacher:
        raise EpistrapError(
            f"oracle_theta=true: checkpoint {str(path)!r} was not trained on the true θ "
            "(agent.belief_teacher=false); only an RMA teacher reads it"
        )


def _spec(ckpt: dict, agent_cfg, low, high, env_id, path) -> InputSpec:
    """The checkpoint's inputs: recorded, else derived from its config (pre-#39)."""
    rec = ckpt.get(SPEC_KEY)
    if rec is not None:
        ctx = InputContext(int(rec["env_obs_dim"]), low.numpy(), high.numpy(),
                           str(rec.get("belief", "")), env_id)  # fmt: skip
        return InputSpec(tuple(rec["names"]), ctx, tuple(int(w) for w in rec["widths"]))
    names = tuple(input_names(agent_cfg))
    belief = belief_of(agent_cfg)
    extra = 0
    for name in names:  # a width needs its block built: only the belief's (once, n = 1)
        if name == "prev_action":
            extra += int(low.shape[0])
            continue
        ctx = InputContext(0, low.numpy(), high.numpy(), belief, env_id)
        try:
            extra += int(INPUTS[name](ctx, 1).width)
        except EpistrapError as e:
            raise EpistrapError(f"checkpoint {str(path)!r} reads agent.belief_input: {e}") from None
    ctx = InputContext(int(ckpt["obs_dim"]) - extra, low.numpy(), high.numpy(), belief, env_id)
    return InputSpec(names, ctx)


def load_policy(path, obs_dim: int | None = None, env_name: str | None = None,
                oracle_theta: bool = False) -> Policy:  # fmt: skip
    """The :class:`Policy` of ``checkpoint.pt``. Names the mismatch if the checkpoint was
    trained on an env with another observation size. ``oracle_theta``: load an RMA teacher
    (``agent.belief_teacher``), whose runner then reads the true θ; any other checkpoint is
    then a one-line error, as a teacher is without it."""
    ckpt = load_checkpoint(path)
    agent_cfg = OmegaConf.create(ckpt["config"]["agent"])
    trained_env = ckpt["config"].get("env", {}).get("gym_id")
    spec = input_spec_of(ckpt, path, env_name)
    _check_oracle(path, spec.privileged, oracle_theta)
    env_obs = int(spec.ctx.obs_dim)
    if obs_dim is not None and env_obs != int(obs_dim):
        raise EpistrapError(
            f"checkpoint {str(path)!r} was trained on {trained_env or '?'} "
            f"(obs dim {env_obs}), but env {env_name} has obs dim {obs_dim}"
        )
    agent = agent_of(ckpt, path)
    return Policy(agent.actor, agent_cfg, ckpt, spec)


def agent_of(ckpt: dict, path) -> Agent:
    """The checkpoint's :class:`~epistrap.policy.networks.Agent` with its actor's weights (the
    observation normaliser, memory and heads it shares with the actor), in eval mode; the
    critic stays untrained (a checkpoint's evaluation never reads it)."""
    agent_cfg = OmegaConf.create(ckpt["config"]["agent"])
    act_dim = int(ckpt.get("action_dim", 0))
    low, high = _bounds(ckpt, act_dim)
    agent = build_agent(
        agent_cfg, int(ckpt["obs_dim"]), Bounded(low=low, high=high, shape=(act_dim,))
    )
    try:
        agent.actor.load_state_dict(ckpt["actor"])
    except RuntimeError as e:
        raise EpistrapError(
            f"checkpoint {str(path)!r}: actor weights do not fit its config "
            f"(memory {memory_of(agent_cfg)}: {str(e).splitlines()[0][:160]})"
        ) from None
    agent.actor.eval()
    return agent


def input_spec_of(ckpt: dict, path, env_id: str | None = None) -> InputSpec:
    """The inputs of a loaded checkpoint dict (no actor built, no teacher check)."""
    agent_cfg = OmegaConf.create(ckpt["config"]["agent"])
    low, high = _bounds(ckpt, int(ckpt.get("action_dim", 0)))
    trained_env = ckpt["config"].get("env", {}).get("gym_id")
    return _spec(ckpt, agent_cfg, low, high, env_id or trained_env, path)
