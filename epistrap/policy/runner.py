"""One rollout engine for a trained policy outside the collector: ``evaluate``, κ pre-training
and ``calibrate`` step N plain gymnasium envs with it (training steps the same modules through
TorchRL's ``Collector``, which reads the same primers).

Recurrent state keys and shapes come from the module's own primers
(``get_primers_from_module``), never from names written here, so any registered memory works.
Observation normalisation is inside the actor: raw (agent-facing) observations go in. What the
policy reads beyond them (its previous action, the belief's features, the true θ) is its
:class:`~epistrap.policy.inputs.InputSpec`, the same blocks the training env appended.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from epistrap.policy.inputs import InputSpec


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
    batch samples from torch's global RNG. ``inputs``: the blocks the policy reads after the
    observation (:func:`epistrap.policy.load.load_policy` gives them); a block that reads the
    true θ (an RMA teacher under ``oracle_theta=true``) gets it from :meth:`see_privileged`."""

    def __init__(self, actor, n_envs: int, deterministic: bool = True, seeds=None,
                 inputs: InputSpec | None = None):  # fmt: skip
        self.actor, self.n = actor, int(n_envs)
        self.generators = (
            None
            if deterministic or seeds is None
            else [
                torch.Generator().manual_seed(int(s))
                for s in np.broadcast_to(np.asarray(seeds), (self.n,))
            ]
        )
        self.inputs = inputs.build(self.n) if inputs is not None and inputs.names else None
        self.spec = recurrent_state_spec(actor)
        self.mode = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
        self.fast = GreedyLSTMActor.of(actor) if deterministic and not actor.training else None
        self.state: dict[str, torch.Tensor] = {}
        self.is_init = torch.ones(self.n, 1, dtype=torch.bool)
        self.reset()

    @property
    def needs_privileged(self) -> bool:
        return bool(self.inputs is not None and self.inputs.privileged)

    def reset(self, envs: np.ndarray | None = None) -> None:
        if self.inputs is not None:
            self.inputs.reset(envs)
        if envs is None:
            self.is_init[:] = True
            self.state = {
                k: self.spec[k].zero().expand(self.n, *self.spec[k].shape).clone()
                for k in self.spec.keys(True, True)
            }
        else:
            self.is_init[torch.as_tensor(envs)] = True

    def see_privileged(self, privileged: list[dict], first: np.ndarray) -> None:
        """Each row's ``info["privileged"]`` for the next ``act`` (``first``: row at a reset);
        evaluator-only, for a policy whose inputs read the true θ."""
        if self.needs_privileged:
            self.inputs.see_privileged(privileged, first)

    def sent(self, envs, actions) -> None:
        """The actions these envs really sent (noise added outside): the next previous action."""
        if self.inputs is not None:
            self.inputs.prev[np.asarray(envs)] = np.asarray(actions, dtype=np.float32)

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        if self.inputs is not None:
            obs = self.inputs.observe(obs)
        obs_t = torch.as_tensor(np.asarray(obs), dtype=torch.float32)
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
        if self.inputs is not None:
            self.inputs.record(action.numpy())
        return action.numpy()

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
