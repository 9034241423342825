"""One rollout engine for a trained policy outside the collector: ``evaluate``, κ pre-training
and ``calibrate`` step N plain gymnasium envs with it (training steps the same modules through
TorchRL's ``Collector``, which reads the same primers).

Recurrent state keys and shapes come from the module's own primers
(``get_primers_from_module``), never from names written here, so any registered memory works.
Observation normalisation is inside the actor: raw (agent-facing) observations go in.
"""

from __future__ import annotations

import numpy as np
import torch
from omegaconf import OmegaConf
from tensordict import TensorDict
from torchrl.data import Bounded
from torchrl.envs.utils import ExplorationType, set_exploration_type

from epistrap.policy.checkpoint import load_checkpoint
from epistrap.policy.networks import build_agent, memory_of
from epistrap.utils import EpistrapError


def recurrent_state_spec(module):
    """Composite spec of the recurrent state a module reads (empty Composite when it has none)."""
    from torchrl.data import Composite
    from torchrl.modules.utils import get_primers_from_module

    primer = get_primers_from_module(module, warn=False)
    return primer.primers if primer is not None else Composite()


class GreedyLSTMActor:
    """The greedy (deterministic) action of the LSTM actor that ``build_agent`` makes, computed
    with its own modules but without the tensordict plumbing: the evaluator's hot path (one call
    per env step for all envs). Same ops as TorchRL's path — a test checks equal actions and
    states. :meth:`of` returns None for any other actor (another memory, an MLP), which then
    takes the general path."""

    def __init__(self, norm, lstm, mlp, low, high, keys):
        self.norm, self.lstm, self.mlp, self.keys = norm, lstm, mlp, keys
        self.affine = bool((low != -1).any() or (high != 1).any())
        self.loc, self.scale = (high + low) / 2, (high - low) / 2

    @classmethod
    def of(cls, actor) -> GreedyLSTMActor | None:
        from torchrl.modules import LSTMModule

        try:
            mods = list(actor.module[0].module)
            lstm_mod, head = mods[1], mods[2].module
            kw = actor.module[1].distribution_kwargs
            ok = (
                len(mods) == 3
                and isinstance(lstm_mod, LSTMModule)
                and lstm_mod.lstm.num_layers == 1
                and actor.module[1].distribution_class.__name__ == "TanhNormal"
                and not kw.get("tanh_loc", False)
            )
        except (AttributeError, IndexError, TypeError):
            return None
        if not ok:
            return None
        return cls(
            mods[0].module,
            lstm_mod.lstm,
            head[0],
            kw["low"],
            kw["high"],
            list(lstm_mod.in_keys[1:3]),
        )

    @torch.no_grad()
    def __call__(self, obs: torch.Tensor, is_init: torch.Tensor, state: dict) -> tuple:
        h, c = (state[k] for k in self.keys)  # [N, 1, H] (num_layers = 1)
        reset = is_init.reshape(-1, 1, 1)
        h = torch.where(reset, torch.zeros_like(h), h).transpose(0, 1).contiguous()
        c = torch.where(reset, torch.zeros_like(c), c).transpose(0, 1).contiguous()
        y, (h, c) = self.lstm(self.norm(obs).unsqueeze(1), (h, c))
        action = torch.tanh(self.mlp(y.squeeze(1)))
        lim = 1.0 - torch.finfo(action.dtype).resolution  # TorchRL's SafeTanhTransform clamp
        action = action.clamp(-lim, lim)
        if self.affine:
            action = action * self.scale + self.loc
        return action, {self.keys[0]: h.transpose(0, 1), self.keys[1]: c.transpose(0, 1)}


class PolicyRunner:
    """``act(obs [N, obs_dim]) -> actions [N, act_dim]``, carrying each env's recurrent state.
    ``reset()`` starts new episodes in all envs, ``reset(envs)`` in some (they get ``is_init``,
    which makes the memory restart from zeros at their next step).

    ``seeds`` (one int per env; stochastic runs only): each env samples its action noise from its
    own generator, so envs given the same seed (one episode under C1..C4) draw the same noise
    at every step and stay paired until their observations differ. Without seeds the whole
    batch samples from torch's global RNG."""

    def __init__(self, actor, n_envs: int, deterministic: bool = True, seeds=None):
        self.actor, self.n = actor, int(n_envs)
        self.generators = (
            None
            if deterministic or seeds is None
            else [
                torch.Generator().manual_seed(int(s))
                for s in np.broadcast_to(np.asarray(seeds), (self.n,))
            ]
        )
        # agent.prev_action: the policy also reads its previous action (set by load_actor)
        self.prev_action_dim = int(getattr(actor, "prev_action_dim", 0))
        self.last_action = torch.zeros(self.n, self.prev_action_dim)
        # agent.belief_input: the policy also reads the frozen belief's features (#21)
        self.belief_name = str(getattr(actor, "belief_input", "") or "")
        self.belief_in = None
        self.spec = recurrent_state_spec(actor)
        self.mode = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
        self.fast = GreedyLSTMActor.of(actor) if deterministic and not actor.training else None
        self.state: dict[str, torch.Tensor] = {}
        self.is_init = torch.ones(self.n, 1, dtype=torch.bool)
        self.reset()

    def reset(self, envs: np.ndarray | None = None) -> None:
        if self.belief_in is not None:
            self.belief_in.reset(envs)
        if envs is None:
            self.is_init[:] = True
            self.last_action.zero_()
            self.state = {
                k: self.spec[k].zero().expand(self.n, *self.spec[k].shape).clone()
                for k in self.spec.keys(True, True)
            }
        else:
            self.is_init[torch.as_tensor(envs)] = True
            self.last_action[torch.as_tensor(envs)] = 0.0

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        obs_t = torch.as_tensor(np.asarray(obs), dtype=torch.float32)
        if self.prev_action_dim:
            obs_t = torch.cat([obs_t, self.last_action], -1)
        if self.belief_name:
            obs_t = torch.cat([obs_t, torch.as_tensor(self._belief_features(obs))], -1)
        if self.fast is not None and set(self.state) == set(self.fast.keys):
            action, self.state = self.fast(obs_t, self.is_init, self.state)
        else:
            td = TensorDict(
                {"observation": obs_t, "is_init": self.is_init.clone(), **self.state},
                batch_size=[self.n],
            )
            with set_exploration_type(
                self.mode if self.generators is None else ExplorationType.DETERMINISTIC
            ):
                td = self.actor(td)
            self.state = {k: td["next", k] for k in self.state}
            action = td["action"] if self.generators is None else self._paired_sample(td)
        self.is_init[:] = False
        if self.prev_action_dim:
            self.last_action = action.clone()
        if self.belief_in is not None:
            self.belief_in.record(action.numpy())
        return action.numpy()

    def _belief_features(self, obs: np.ndarray) -> np.ndarray:
        if self.belief_in is None:  # built at the first step: the env's obs size is known there
            from epistrap.belief.conditioning import BeliefInput

            obs = np.asarray(obs)
            act_dim = int(self.actor.belief_act_dim)  # set by load_actor
            self.belief_in = BeliefInput(self.belief_name, obs.shape[1], act_dim, self.n)
        return self.belief_in.features(obs)

    def _paired_sample(self, td) -> torch.Tensor:
        """The actor's distribution sampled with each env's own standard-normal draw (what
        ``rsample`` computes: the base Normal's loc + scale·ε through the Tanh transforms)."""
        dist = self.actor.build_dist_from_params(
            td
        )  # from the loc/scale just computed: no second pass
        eps = torch.stack([torch.randn(td["loc"].shape[-1], generator=g) for g in self.generators])
        x = td["loc"] + td["scale"] * eps
        for transform in dist.transforms:
            x = transform(x)
        return x


def load_actor(path, obs_dim: int | None = None, env_name: str | None = None,
               oracle_theta: bool = False):  # fmt: skip
    """(actor, agent_cfg, checkpoint dict) from ``checkpoint.pt``. Names the mismatch if the
    checkpoint was trained on an env with another observation size. ``oracle_theta``: load an
    RMA teacher (``agent.belief_teacher``) for :class:`~epistrap.policy.oracle.OracleRunner`;
    any other checkpoint is then a one-line error, as a teacher is without it."""
    ckpt = load_checkpoint(path)
    agent_cfg = OmegaConf.create(ckpt["config"]["agent"])
    act_dim = int(ckpt.get("action_dim", 0))
    prev = act_dim if agent_cfg.get("prev_action", False) else 0
    belief = str(agent_cfg.get("belief_input", "") or "")
    teacher = bool(agent_cfg.get("belief_teacher", False))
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
    trained_env = ckpt["config"].get("env", {}).get("gym_id")
    extra = input_extra(agent_cfg, act_dim, path, env_id=env_name or trained_env)
    if obs_dim is not None and int(ckpt["obs_dim"]) != int(obs_dim) + extra:
        raise EpistrapError(
            f"checkpoint {str(path)!r} was trained on {trained_env or '?'} "
            f"(obs dim {int(ckpt['obs_dim']) - extra}), but env {env_name} has obs dim {obs_dim}"
        )
    low = torch.tensor(ckpt.get("action_low", [-1.0] * act_dim), dtype=torch.float32).reshape(-1)[
        -act_dim:
    ]
    high = torch.tensor(ckpt.get("action_high", [1.0] * act_dim), dtype=torch.float32).reshape(-1)[
        -act_dim:
    ]
    spec = Bounded(low=low, high=high, shape=(act_dim,))
    agent = build_agent(agent_cfg, int(ckpt["obs_dim"]), spec)
    try:
        agent.actor.load_state_dict(ckpt["actor"])
    except RuntimeError as e:
        raise EpistrapError(
            f"checkpoint {str(path)!r}: actor weights do not fit its config "
            f"(memory {memory_of(agent_cfg)}: {str(e).splitlines()[0][:160]})"
        ) from None
    agent.actor.eval()
    agent.actor.prev_action_dim = prev
    agent.actor.belief_input, agent.actor.belief_act_dim = belief, act_dim
    agent.actor.oracle_theta = teacher  # the driver runs it in an OracleRunner
    return agent.actor, agent_cfg, ckpt


def input_extra(agent_cfg, act_dim: int, path, env_id: str | None = None) -> int:
    """What the policy reads beyond the env's observation: its last action
    (``agent.prev_action``) and the belief's features (``agent.belief_input``; with ``env_id``
    a belief trained on another env is a one-line error)."""
    prev = int(act_dim) if agent_cfg.get("prev_action", False) else 0
    belief = str(agent_cfg.get("belief_input", "") or "")
    return prev + (_belief_width(belief, path, env_id) if belief else 0)


def _belief_width(name: str, path, env_id: str | None) -> int:
    """F of the belief's policy features (one-line error for a belief that does not load)."""
    from epistrap.belief.conditioning import load, n_features

    try:
        belief = load(name, obs_dim=None, env_id=env_id)
    except EpistrapError as e:
        raise EpistrapError(f"checkpoint {str(path)!r} reads agent.belief_input: {e}") from None
    return n_features(belief)
