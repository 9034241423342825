"""``agent.trainer=ppo_distil``: PPO with a specialist's actions as a behaviour-cloning target on
the steps it is for (#36, design 6).

Why: on the paper grid every randomised PPO recipe fell in every gear x0.6 episode — with 2-3x
the draws, with the exact θ as input, with the shift on from step 0 — while one policy trained
on gear x0.6 alone walks there at 3,326 without falling. The randomised policy never finds the
low-gear gait by its own exploration; here it is shown it. Per minibatch the loss is

    L = L_PPO + coeff · mean over expert steps of ||tanh(μ_θ(h_t)) − tanh(μ_E(h^E_t))||² / d

with μ the actors' TanhNormal ``loc`` (tanh of it: the greedy action, as
:func:`~epistrap.rl.smoothness.mean_action`), d the action dimension, h^E_t the expert's own
memory run over the same observations (reset at every episode start, carried across batches),
and the expert steps those the env marks as gear-shifted (:class:`~epistrap.envs.teaching.
GearShifted`: some actuator at most ``distil.gear_below`` of its nominal gear, in force) past
the shift's first ``distil.after_steps`` (which no policy on observations can tell apart). The
expert is queried on the states the learner visits (DAgger's choice: the learner is taught
where it goes, not where the expert would have gone), after collection, on plain tensors.

The gear signal is training-only, next to the reward: the policy reads ``observation`` only, so
a distilled checkpoint is evaluated, shipped and compared as any PPO policy. It resumes from a
PPO checkpoint (same state: a loss term more).

``distil.other_expert`` adds a second term of the same form (weight ``distil.other_coeff``) on
the steps with no gear shift in force (count 0; the first ``after_steps`` of a shift belong to
neither), or with ``distil.other_on=sensing`` on those of them where an observation stressor or
an action delay is in force past its first ``after_steps``
(:class:`~epistrap.envs.teaching.SensingShifted`): two gaits held at once while PPO widens the
policy, e.g. the switch specialist's on low gear and a randomised policy's on masks and delays
(#36 6g).
"""

from __future__ import annotations

from pathlib import Path

import torch
from omegaconf import DictConfig
from tensordict import TensorDictBase
from torchrl.modules import GRUModule, LSTMModule

from epistrap.policy.checkpoint import load_checkpoint
from epistrap.policy.load import agent_of, input_spec_of
from epistrap.policy.networks import Agent
from epistrap.rl.fused import rnn_step, state_keys
from epistrap.rl.smoothness import mean_action
from epistrap.rl.torchrl_env import GEAR_SHIFTED_KEY, SENSING_SHIFTED_KEY
from epistrap.rl.trainer import PPOTrainer, register_trainer
from epistrap.utils import EpistrapError

#: root keys the distilling trainer adds to each batch (trainer-side; never policy inputs)
EXPERT_ACTION, EXPERT_STEP = "expert_action", "expert_step"
#: the same for the second expert (distil.other_expert), on the unshifted steps
OTHER_ACTION, OTHER_STEP = "other_action", "other_step"
#: the second expert's steps (distil.other_on)
OTHER_ON = ("unshifted", "sensing")


def validate_distil(agent_cfg) -> None:
    """One-line errors for a distil config the trainer cannot run."""
    d = agent_cfg.distil
    if not str(d.expert):
        raise EpistrapError("agent.trainer=ppo_distil: set agent.distil.expert=<checkpoint.pt>")
    if agent_cfg.collector not in ("lean", "lean_sync"):
        raise EpistrapError(
            f"agent.collector={agent_cfg.collector}: agent.trainer=ppo_distil reads the env's "
            "gear signal through the lean collector; use agent.collector=lean or lean_sync"
        )
    for key in ("coeff", "other_coeff"):
        if not float(d[key]) >= 0:
            raise EpistrapError(f"agent.distil.{key}={d[key]!r}: expected a weight >= 0")
    if not 0.0 < float(d.gear_below) <= 1.0:
        raise EpistrapError(f"agent.distil.gear_below={d.gear_below!r}: expected a ratio in (0, 1]")
    if str(d.other_on) not in OTHER_ON:
        raise EpistrapError(f"agent.distil.other_on={d.other_on!r}: expected one of {OTHER_ON}")
    if int(d.after_steps) < 0:
        raise EpistrapError(f"agent.distil.after_steps={d.after_steps!r}: expected steps >= 0")


def load_expert(
    path: str | Path, learner_spec: dict, act_dim: int, key: str = "expert"
) -> tuple[Agent, int]:
    """The expert's agent (frozen) and its input width: it must read what the learner reads, or
    a leading part of it (the same env observation and the first of the learner's blocks, e.g.
    an RMA teacher taught by a policy on observation + previous action). ``key``: the config
    entry the path came from (``expert`` or ``other_expert``), named in errors."""
    ckpt = load_checkpoint(path)
    name = f"agent.distil.{key}={str(path)!r}"
    spec = input_spec_of(ckpt, path)
    if spec.privileged:
        raise EpistrapError(f"{name} reads the true θ (an RMA teacher): use a policy on inputs")
    names, env_obs = tuple(learner_spec["names"]), int(learner_spec["env_obs_dim"])
    width = int(ckpt["obs_dim"])
    if (
        int(spec.ctx.obs_dim) != env_obs
        or tuple(spec.names) != names[: len(spec.names)]
        or int(ckpt.get("action_dim", act_dim)) != act_dim
    ):
        raise EpistrapError(
            f"{name}: its policy reads {width} inputs (observation {spec.ctx.obs_dim} + "
            f"{list(spec.names)}) and acts in {ckpt.get('action_dim')} dims; this run reads "
            f"observation {env_obs} + {list(names)} and acts in {act_dim} (train the expert "
            "with the learner's agent.prev_action / inputs, or a leading part of them)"
        )
    agent = agent_of(ckpt, path)
    mem = agent.actor_memory
    if mem is not None and not isinstance(mem, (LSTMModule, GRUModule)):
        raise EpistrapError(f"{name}: its memory {type(mem).__name__} is not an LSTM or GRU")
    for p in agent.actor.parameters():
        p.requires_grad_(False)
    return agent, width


class ExpertRunner:
    """The expert's greedy actions ``[N, T, d]`` for each batch, its memory carried per env from
    one batch to the next (the lean collector's rows continue their envs' episodes)."""

    def __init__(self, expert: Agent, width: int | None = None):
        #: the expert reads the first ``width`` columns of the learner's input (None: all)
        self.expert, self.width, self.states = expert, width, None

    def restart(self) -> None:
        """Fresh envs (a new collector): the memory restarts with them."""
        self.states = None

    @torch.no_grad()
    def __call__(self, observation: torch.Tensor, is_init: torch.Tensor) -> torch.Tensor:
        e = self.expert
        x = e.obs_norm(observation if self.width is None else observation[..., : self.width])
        if e.actor_memory is None:
            return mean_action(e.loc_net(x)[0])
        n, t = is_init.shape
        if self.states is None:
            rnn = getattr(e.actor_memory, "lstm", None) or e.actor_memory.gru
            shape = (n, rnn.num_layers, rnn.hidden_size)
            self.states = tuple(torch.zeros(shape) for _ in state_keys(e.actor_memory))
        outs = []
        for k in range(t):
            y, self.states = rnn_step(e.actor_memory, x[:, k], self.states, is_init[:, k])
            outs.append(y)
        return mean_action(e.loc_net(torch.stack(outs, 1))[0])


@register_trainer("ppo_distil")
class DistilPPOTrainer(PPOTrainer):
    """PPO + behaviour cloning toward ``agent.distil.expert`` on gear-shifted steps (and toward
    ``agent.distil.other_expert``, if set, on the unshifted ones: all, or with ``other_on=sensing``
    those with a mask or delay in force)."""

    resumes_from = ("ppo",)

    def __init__(self, cfg: DictConfig, run_dir: Path):
        validate_distil(cfg.agent)
        super().__init__(cfg, run_dir)
        d = self.a.distil
        self.distil_coeff, self.other_coeff = float(d.coeff), float(d.other_coeff)
        spec, act_dim = self.input_spec(), int(self.action_spec.shape[-1])
        self.expert = ExpertRunner(*load_expert(d.expert, spec, act_dim))
        self.other = None
        if str(d.other_expert):
            self.other = ExpertRunner(*load_expert(d.other_expert, spec, act_dim, "other_expert"))
        self.after_steps = int(d.after_steps)
        self.fused_loss.keep_loc = True  # the BC term reads the actor's loc

    def signal_options(self) -> dict:
        return {**super().signal_options(), "gear_below": float(self.a.distil.gear_below)}

    def signal_keys(self) -> tuple[str, ...]:
        return (*super().signal_keys(), GEAR_SHIFTED_KEY, SENSING_SHIFTED_KEY)

    def make_collector(self, remaining: int):
        for runner in (self.expert, self.other):
            if runner is not None:
                runner.restart()
        return super().make_collector(remaining)

    def process_batch(self, batch: TensorDictBase) -> TensorDictBase:
        """The expert's actions and the expert steps into the batch's root (``items`` keeps
        root entries only), then PPO's reward processing."""
        obs, is_init = batch["observation"], batch["is_init"].squeeze(-1)
        batch.set(EXPERT_ACTION, self.expert(obs, is_init))
        # next/gear_shifted: the shifted steps in a row up to the one taken from this row's
        # observation; the first after_steps of a shift are left to PPO
        shifted = batch["next", GEAR_SHIFTED_KEY].reshape(batch.shape)
        batch.set(EXPERT_STEP, shifted > self.after_steps + 0.5)
        if self.other is not None:
            batch.set(OTHER_ACTION, self.other(obs, is_init))
            other = shifted < 0.5
            if str(self.a.distil.other_on) == "sensing":
                sensing = batch["next", SENSING_SHIFTED_KEY].reshape(batch.shape)
                other = other & (sensing > self.after_steps + 0.5)
            batch.set(OTHER_STEP, other)
        return super().process_batch(batch)

    def extra_losses(self, minibatch: TensorDictBase, loss_td) -> dict[str, torch.Tensor]:
        act = mean_action(loss_td["loc"])
        terms = {"distil": self.distil_coeff * _cloning(act, minibatch, EXPERT_ACTION, EXPERT_STEP)}
        if self.other is not None:
            terms["distil_other"] = self.other_coeff * _cloning(
                act, minibatch, OTHER_ACTION, OTHER_STEP
            )
        return terms

    def on_iteration_end(self, batch: TensorDictBase, row: dict) -> None:
        row["expert_share"] = float(batch[EXPERT_STEP].float().mean())
        if self.other is not None:
            row["other_share"] = float(batch[OTHER_STEP].float().mean())


def _cloning(act: torch.Tensor, minibatch: TensorDictBase, target: str, step: str) -> torch.Tensor:
    """mean over the marked steps of ||act − target||² / d (0 when none is marked)."""
    gap = (act - minibatch[target]).pow(2).mean(-1)
    mask = minibatch[step].reshape(gap.shape)
    return torch.where(mask, gap, torch.zeros_like(gap)).sum() / mask.sum().clamp_min(1)
