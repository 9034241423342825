"""Streaming inference for a batch of envs (paper Sec. 5.1: the amortised belief b_t(θ) the
agent's κ and the evaluator read online).

    from epistrap.belief import Belief
    b = Belief.load("walker2d", obs_dim=17, env_id="Walker2d-v5")   # or a belief.pt path
    b.reset(n_envs)
    post = b.step(obs, prev_action)     # o_t [N, d], a_{t−1} [N, a] (anything at t = 0)
    b.reset(done)                       # bool [N]: those envs start new episodes

``step`` reads only :data:`Belief.INPUTS` (the observation and the previous action); it never
sees ``info``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from epistrap.belief.features import INPUT_FIELDS, FeatureState
from epistrap.belief.model import FORMAT, BeliefNet, net_from_checkpoint
from epistrap.belief.posterior import Posterior, from_outputs
from epistrap.utils import EpistrapError

#: shipped beliefs: name -> folder under epistrap/assets/
BELIEFS = {"walker2d": "walker2d_belief"}
CHECKPOINT = "belief.pt"


def belief_dir(name: str) -> Path:
    from epistrap.paths import assets_dir

    return assets_dir() / BELIEFS[name]


def resolve_belief(value) -> Path:
    """``belief.checkpoint`` value -> a ``belief.pt``: a shipped name, a file, or a run dir."""
    value = str(value)
    if value in BELIEFS:
        return belief_dir(value) / CHECKPOINT
    path = Path(value).expanduser()
    if path.is_dir():
        path = path / CHECKPOINT
    if not path.is_file():
        raise EpistrapError(
            f"belief={value!r}: not a shipped belief ({', '.join(BELIEFS)}) nor a belief.pt file"
        )
    return path


def read_checkpoint(path: Path, fmt: str = FORMAT, what: str = "belief") -> dict:
    """The dict saved at ``path`` in format ``fmt``; a one-line error naming ``what`` for an
    unreadable file or another format (the belief's and the θ model's files)."""
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as e:  # noqa: BLE001 - any unreadable file is the same one-line error
        raise EpistrapError(f"{what} {str(path)!r}: unreadable ({type(e).__name__})") from None
    if not isinstance(ckpt, dict) or ckpt.get("format") != fmt:
        raise EpistrapError(f"{what} {str(path)!r}: not an epistrap {what} checkpoint ({fmt})")
    return ckpt


def check_env(ckpt: dict, path, obs_dim: int | None, env_id: str | None) -> None:
    """One line naming both sides when the belief was trained on another env / obs size."""
    spec = ckpt["spec"]
    bad_dim = obs_dim is not None and int(spec["obs_dim"]) != int(obs_dim)
    bad_env = env_id is not None and str(spec["env_id"]) != str(env_id)
    if bad_dim or bad_env:
        here = f"env {env_id or '?'}" + (f" has obs dim {obs_dim}" if obs_dim is not None else "")
        raise EpistrapError(
            f"belief {str(path)!r} was trained on {spec['env_id']} (obs dim {spec['obs_dim']}), "
            f"but {here}"
        )


class Belief:
    """A trained belief streaming over N envs."""

    INPUTS = INPUT_FIELDS

    def __init__(self, net: BeliefNet, source: str = "", meta: dict | None = None):
        self.net, self.spec, self.source = net.eval(), net.spec, source
        self.meta = dict(meta or {})
        self.state = FeatureState(net.fs, 0)
        self.h: torch.Tensor | None = None

    @classmethod
    def load(cls, path_or_name, obs_dim: int | None = None, env_id: str | None = None) -> Belief:
        """A shipped belief by name or a ``belief.pt`` / run dir; with ``obs_dim`` / ``env_id``
        a belief trained elsewhere is a one-line error naming both."""
        path = resolve_belief(path_or_name)
        ckpt = read_checkpoint(path)
        check_env(ckpt, path, obs_dim, env_id)
        meta = {k: ckpt.get(k) for k in ("config", "trained")}
        return cls(net_from_checkpoint(ckpt), str(path), meta)

    def reset(self, n_or_mask) -> None:
        """``reset(n)``: a new batch of n envs; ``reset(mask)`` (bool ``[N]``): those envs start a
        new episode (memory and history cleared), the others carry on."""
        if isinstance(n_or_mask, (int, np.integer)):
            self.state.reset(int(n_or_mask))
            self.h = torch.zeros(1, int(n_or_mask), self.net.hidden)
            return
        mask = np.asarray(n_or_mask, dtype=bool).reshape(-1)
        if len(mask) != self.state.n:
            raise EpistrapError(f"belief.reset: mask of {len(mask)} envs, batch has {self.state.n}")
        self.state.reset_envs(mask)
        self.h[:, torch.as_tensor(mask)] = 0.0

    @torch.no_grad()
    def step(self, obs, prev_action) -> Posterior:
        """q_t(θ) for every env from o_t and a_{t−1}."""
        if self.h is None:
            raise EpistrapError("belief.step before belief.reset(n)")
        x = torch.as_tensor(self.state.step(obs, prev_action)).unsqueeze(1)
        outs, self.h = self.net(x, self.h)
        last = {
            k: tuple(t[:, 0] for t in v) if isinstance(v, tuple) else v[:, 0]
            for k, v in outs.items()
        }
        return from_outputs(self.spec, last)


def load_belief(belief_cfg, env_cfg=None, obs_dim: int | None = None) -> Belief | None:
    """The belief a ``belief`` config group names (``belief=none``: None)."""
    from epistrap.utils.config import get

    ref = get(belief_cfg, "checkpoint")
    if ref in (None, "", "none"):
        return None
    return Belief.load(ref, obs_dim=obs_dim, env_id=get(env_cfg, "gym_id"))
