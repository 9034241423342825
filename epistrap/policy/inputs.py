"""What a policy reads beyond the env's observation (issue #39): one implementation, used as
the training env's vector wrapper (:class:`InputsWrapper`) and inside the evaluation runner
(:class:`~epistrap.policy.runner.PolicyRunner`), recorded in the checkpoint (:func:`spec_of`).

A policy's input is ``[o_t, block_1, block_2, …]``: the env's observation, then one block of
columns per :class:`PolicyInput`, in the order :func:`input_names` gives. The blocks epistrap
ships:

- ``prev_action``: a_{t−1} (zeros at an episode's start; ``agent.prev_action=true``). Under an
  action delay the Markov state is (s_t, a_{t−1}, …, a_{t−d}), and a sampling policy cannot
  recover its own noisy past actions from observations, so RMA- and RL²-style agents read them.
- ``belief``: the frozen belief's summary of q_t(θ) (:func:`epistrap.belief.conditioning.
  policy_features`; ``agent.belief_input=NAME``; RMA's policy conditioned on an estimate of the
  environment's parameters, Kumar et al. 2021), stepped on o_t and a_{t−1}.
- ``teacher_theta``: the *true* θ in the belief's feature format (RMA phase 1,
  ``agent.belief_teacher=true``; :mod:`epistrap.belief.teacher`). It reads the privileged
  channel, so it is training-only unless the evaluator is asked for the exact-θ upper bound
  (``oracle_theta=true``): a runner whose inputs read it needs :meth:`PolicyInputs.see_privileged`.

This is the one module that reads ``agent.prev_action``, ``agent.belief_input``,
``agent.belief_teacher`` and ``agent.inputs``. A new input is one class registered with
:func:`register_input` and its name in ``agent.inputs`` (appended after the blocks above).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from epistrap.utils import EpistrapError

#: name -> input class (:func:`register_input`)
INPUTS: dict[str, type[PolicyInput]] = {}
#: the checkpoint key that records a policy's inputs (:func:`spec_of`)
SPEC_KEY = "policy_inputs"


def register_input(name: str):
    """Class decorator: make ``name`` a value of ``agent.inputs``."""

    def deco(cls):
        cls.name = name
        INPUTS[name] = cls
        return cls

    return deco


@dataclass(frozen=True)
class InputContext:
    """What an input may need to know about the env and the agent."""

    obs_dim: int  # the env's observation width (the policy's input starts with it)
    act_low: np.ndarray
    act_high: np.ndarray
    belief: str = ""  # agent.belief_input
    env_id: str | None = None

    @property
    def act_dim(self) -> int:
        return int(np.asarray(self.act_low).reshape(-1).shape[0])


class PolicyInput:
    """One block of columns after the observation, for ``n`` envs. Subclasses set ``width``
    (and ``low`` / ``high`` when the block is bounded) in ``__init__`` and compute
    :meth:`features`; :meth:`reset` restarts some envs' episodes (``mask``; None: all)."""

    name: ClassVar[str] = ""
    #: reads the privileged channel (``features`` gets each row's ``info["privileged"]``)
    privileged: ClassVar[bool] = False
    width: int = 0

    def __init__(self, ctx: InputContext, n: int):
        self.ctx, self.n = ctx, int(n)

    @property
    def low(self) -> np.ndarray:
        return np.full(self.width, -np.inf)

    @property
    def high(self) -> np.ndarray:
        return np.full(self.width, np.inf)

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Episodes restart in the envs of ``mask`` (all with None)."""

    def features(self, obs, prev_action, privileged, first) -> np.ndarray:
        """``[n, width]`` from the env's observations ``[n, obs_dim]``, the previous actions
        ``[n, act_dim]`` (zeros at a start), each row's privileged dict (only for
        ``privileged`` inputs, else None) and whether the row is at an episode's start."""
        raise NotImplementedError


@register_input("prev_action")
class PreviousAction(PolicyInput):
    def __init__(self, ctx: InputContext, n: int):
        super().__init__(ctx, n)
        self.width = ctx.act_dim

    @property
    def low(self):
        return np.asarray(self.ctx.act_low, dtype=np.float64).reshape(-1)

    @property
    def high(self):
        return np.asarray(self.ctx.act_high, dtype=np.float64).reshape(-1)

    def features(self, obs, prev_action, privileged, first):
        return prev_action


@register_input("belief")
class BeliefFeatures(PolicyInput):
    """The frozen belief, one batched step per env step (the PPO update reads the features
    stored with each observation, so nothing is differentiated through it)."""

    def __init__(self, ctx: InputContext, n: int):
        from epistrap.belief.conditioning import load, n_features

        super().__init__(ctx, n)
        self.belief = load(ctx.belief, ctx.obs_dim or None, ctx.env_id)  # 0: width probe
        self.width = n_features(self.belief)
        self.belief.reset(self.n)

    def reset(self, mask=None):
        self.belief.reset(self.n if mask is None else mask)

    def features(self, obs, prev_action, privileged, first):
        from epistrap.belief.conditioning import policy_features

        return policy_features(self.belief.step(obs.astype(np.float32), prev_action))


@register_input("teacher_theta")
class TeacherTheta(PolicyInput):
    """The true θ's features in the format of the belief ``agent.belief_input``."""

    privileged = True

    def __init__(self, ctx: InputContext, n: int):
        from epistrap.belief.teacher import TeacherFeatures

        super().__init__(ctx, n)
        self.teacher = TeacherFeatures(ctx.belief, ctx.env_id)
        self.width = self.teacher.width

    def features(self, obs, prev_action, privileged, first):
        return np.stack([self.teacher(p, bool(f)) for p, f in zip(privileged, first, strict=True)])


def input_names(agent_cfg: Any) -> list[str]:
    """The blocks an ``agent`` config's policy reads, in order (the one reader of the fields)."""
    names = ["prev_action"] if agent_cfg.get("prev_action", False) else []
    if agent_cfg.get("belief_input", ""):
        names.append("teacher_theta" if agent_cfg.get("belief_teacher", False) else "belief")
    names += [str(x) for x in agent_cfg.get("inputs", None) or []]
    unknown = [x for x in names if x not in INPUTS]
    if unknown:
        raise EpistrapError(f"agent.inputs: unknown input {unknown[0]!r} (known: {sorted(INPUTS)})")
    return names


def belief_of(agent_cfg: Any) -> str:
    """The belief an agent's blocks read (``agent.belief_input``; '' for none)."""
    return str(agent_cfg.get("belief_input", "") or "")


def validate_inputs(a: Any) -> None:
    """The agent config's input fields: known ``agent.inputs``, and options that act on the
    belief's feature columns only with ``agent.belief_input``."""
    input_names(a)  # unknown names: one line
    if belief_of(a):
        return
    if a.get("belief_teacher", False):
        raise EpistrapError(
            "agent.belief_teacher=true: needs agent.belief_input (the belief whose feature "
            "columns the true θ is written in)"
        )
    if not a.get("norm_features", True):
        raise EpistrapError(
            "agent.norm_features=false: needs agent.belief_input (the feature columns it leaves "
            "unnormalised)"
        )
    if a.get("zero_features", False):
        raise EpistrapError(
            "agent.zero_features=true: needs agent.belief_input (the feature columns whose "
            "weights it zeroes)"
        )


def reads_privileged(agent_cfg: Any) -> bool:
    """Whether the policy reads the privileged channel (an RMA teacher): never an agent."""
    return any(INPUTS[x].privileged for x in input_names(agent_cfg))


class PolicyInputs:
    """The blocks of one policy for ``n`` envs, with the previous action they all see."""

    def __init__(self, names: list[str], ctx: InputContext, n: int):
        self.names, self.ctx, self.n = list(names), ctx, int(n)
        self.blocks = [INPUTS[x](ctx, n) for x in self.names]
        self.prev = np.zeros((self.n, ctx.act_dim), np.float32)
        self.privileged = any(b.privileged for b in self.blocks)
        self._rows: tuple[list, np.ndarray] | None = None

    @classmethod
    def of(cls, agent_cfg, ctx: InputContext, n: int) -> PolicyInputs:
        return cls(input_names(agent_cfg), ctx, n)

    @property
    def widths(self) -> list[int]:
        return [int(b.width) for b in self.blocks]

    @property
    def width(self) -> int:
        return sum(self.widths)

    def reset(self, envs=None) -> None:
        """New episodes in all envs, or in ``envs`` (indices or a boolean mask)."""
        mask = None
        if envs is not None:
            mask = np.zeros(self.n, dtype=bool)
            mask[np.asarray(envs)] = True
        for b in self.blocks:
            b.reset(mask)
        self.prev[slice(None) if mask is None else mask] = 0.0

    def see_privileged(self, privileged: list[dict], first) -> None:
        """Each row's ``info["privileged"]`` for the next :meth:`observe` (privileged inputs)."""
        if len(privileged) != self.n:
            raise ValueError(f"{len(privileged)} privileged rows for {self.n} envs")
        self._rows = (list(privileged), np.asarray(first, dtype=bool))

    def observe(self, obs) -> np.ndarray:
        """``[n, obs_dim + width]``: the env's observations with every block appended."""
        obs = np.asarray(obs)[:, : self.ctx.obs_dim]
        if not self.blocks:
            return obs
        rows, self._rows = self._rows, None  # one step's θ, never reused for the next
        if rows is None and self.privileged:  # no privileged channel (κ pre-training): nominal
            rows = ([{}] * self.n, np.ones(self.n, dtype=bool))
        priv, first = rows if rows is not None else (None, None)
        cols = [obs]
        for b in self.blocks:
            cols.append(b.features(obs, self.prev, priv if b.privileged else None, first))
        return np.concatenate([np.asarray(c, dtype=np.float64) for c in cols], axis=1)

    def record(self, actions) -> None:
        """The actions just sent: the next step's previous action."""
        self.prev = np.asarray(actions, dtype=np.float32).reshape(self.n, -1).copy()


@dataclass(frozen=True)
class InputSpec:
    """A policy's blocks for an env (what a checkpoint records: :meth:`to_dict`), built for a
    batch of ``n`` envs by :meth:`build`; ``widths``, when known, are checked then."""

    names: tuple[str, ...]
    ctx: InputContext
    widths: tuple[int, ...] | None = None

    @property
    def privileged(self) -> bool:
        return any(INPUTS[x].privileged for x in self.names)

    def build(self, n: int) -> PolicyInputs:
        try:
            inputs = PolicyInputs(list(self.names), self.ctx, n)
        except EpistrapError as e:
            belief = self.ctx.belief
            raise EpistrapError(f"the policy reads agent.belief_input={belief!r}: {e}") from None
        if self.widths is not None and tuple(inputs.widths) != tuple(self.widths):
            raise EpistrapError(
                f"policy inputs {list(self.names)}: widths {inputs.widths} now, "
                f"{list(self.widths)} when the policy was trained (another belief?)"
            )
        return inputs

    def to_dict(self) -> dict:
        return {"names": list(self.names), "widths": list(self.widths or ()),
                "belief": self.ctx.belief, "env_obs_dim": int(self.ctx.obs_dim)}  # fmt: skip


def recorded_spec(agent_cfg: Any, obs_dim: int, act_low, act_high, env_id=None) -> dict:
    """What a trainer's checkpoint records for a policy of input width ``obs_dim`` (the env's
    observation and every block): the widths come from building each block once, on one env,
    with torch's RNG left as it was (a belief's network draws its initial weights)."""
    import torch

    ctx = InputContext(0, np.asarray(act_low), np.asarray(act_high), belief_of(agent_cfg), env_id)
    names = input_names(agent_cfg)
    with torch.random.fork_rng():
        widths = [int(INPUTS[x](ctx, 1).width) for x in names]
    env_obs = int(obs_dim) - sum(widths)
    return InputSpec(tuple(names), replace(ctx, obs_dim=env_obs), tuple(widths)).to_dict()


class InputsWrapper(gym.vector.VectorWrapper):
    """Training side: the vector env's observations with the policy's blocks appended (what
    the runner appends at evaluation). Privileged inputs read each env's ``info["privileged"]``,
    which :class:`~epistrap.rl.torchrl_env.StripPrivileged` hands over in a
    :class:`PrivilegedRow` (an object gymnasium does not unpack) and this wrapper removes before
    anything agent-side sees the info. With same-step autoreset an env that ends returns its next
    episode's first observation: its blocks restart there, with a zero previous action."""

    def __init__(self, env: gym.vector.VectorEnv, inputs: PolicyInputs):
        super().__init__(env)
        self.inputs, self.n_envs = inputs, env.num_envs
        space = env.single_observation_space
        low = np.concatenate([space.low, *(b.low for b in inputs.blocks)])
        high = np.concatenate([space.high, *(b.high for b in inputs.blocks)])
        self.single_observation_space = gym.spaces.Box(low, high, dtype=np.float64)
        self.observation_space = gym.vector.utils.batch_space(
            self.single_observation_space, self.n_envs
        )
        self.last: np.ndarray | None = None

    @property
    def autoreset_mode(self):  # TorchRL's GymWrapper reads it off the vector env
        return self.env.autoreset_mode

    def _observe(self, obs, info: dict, first: np.ndarray) -> np.ndarray:
        rows = info.pop(PrivilegedRow.KEY, None)
        info.pop("_" + PrivilegedRow.KEY, None)
        if self.inputs.privileged:
            self.inputs.see_privileged([r.privileged if r else {} for r in rows], first)
        self.last = self.inputs.observe(obs)
        return self.last

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.inputs.reset()
        return self._observe(obs, info, np.ones(self.n_envs, dtype=bool)), info

    def step(self, actions):
        prev_last = self.last
        obs, reward, terminated, truncated, info = self.env.step(actions)
        done = np.logical_or(terminated, truncated)
        final_info = info.get("final_info")
        final_rows = final_info.pop(PrivilegedRow.KEY, None) if final_info else None
        if final_info:
            final_info.pop("_" + PrivilegedRow.KEY, None)
        self.inputs.record(actions)
        if done.any():  # same-step autoreset: obs[done] opens a new episode
            self._final_obs(info, done, prev_last, final_rows)
            self.inputs.reset(np.flatnonzero(done))
        return self._observe(obs, info, done), reward, terminated, truncated, info

    def _final_obs(self, info: dict, done, prev_last, final_rows) -> None:
        """An ended episode's last observation (what a truncation bootstraps from): the action
        just sent as its previous action, a privileged block read on that step's own θ, the
        other blocks the step before's (a belief is not stepped on it)."""
        final = info.get("final_obs")
        if final is None or prev_last is None:
            return
        d = self.inputs.ctx.obs_dim
        for i in np.flatnonzero(done):
            if final[i] is None:
                continue
            cols, at = [np.asarray(final[i])[:d]], d
            for block, w in zip(self.inputs.blocks, self.inputs.widths, strict=True):
                if block.name == "prev_action":
                    cols.append(self.inputs.prev[i].astype(np.float64))
                elif block.privileged and final_rows is not None:
                    row = final_rows[i].privileged if final_rows[i] else {}
                    one = block.features(None, None, [row], [False])
                    cols.append(np.asarray(one[0], np.float64))
                else:
                    cols.append(prev_last[i, at : at + w])
                at += w
            final[i] = np.concatenate(cols)


class PrivilegedRow:
    """One env's ``info["privileged"]`` carried through vectorisation unopened (gymnasium would
    unpack a dict into per-key arrays)."""

    KEY = "policy_privileged"
    __slots__ = ("privileged",)

    def __init__(self, privileged: dict | None):
        self.privileged = privileged or {}
