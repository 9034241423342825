"""Stable-Baselines3 / sb3-contrib models as protocol agents (``agent_source=sb3:MODEL.zip``).

The algorithm is read from the zip's ``data`` (its policy class's module): PPO, A2C, SAC, TD3
(and DDPG, a TD3), sb3-contrib's RecurrentPPO and TQC. Actions are ``model.predict(obs,
deterministic=...)``; RecurrentPPO carries its LSTM states per env and gets ``episode_start``
True at every reset, and its ``memory()`` is the actor LSTM's (h, c). VecNormalize statistics
normalise the observations when ``MODEL.zip+STATS.pkl`` names them, or when a
``vecnormalize.pkl`` lies next to the zip or in ``<zip stem>/`` beside it (the RL Zoo layout);
``MODEL.zip+none`` ignores such a file. Frame stacking and other VecEnv wrappers are not
replayed (a model trained with them fails the shape check).
"""

from __future__ import annotations

import importlib
import json
import pickle
import zipfile
from pathlib import Path

import numpy as np

from epistrap.policy.protocol import EnvInfo, LoadedAgent, restart_mask, shape_error
from epistrap.utils import EpistrapError

#: policy class module prefix -> (package, algorithm class)
ALGORITHMS = (
    ("sb3_contrib.common.recurrent", "sb3_contrib", "RecurrentPPO"),
    ("sb3_contrib.tqc", "sb3_contrib", "TQC"),
    ("stable_baselines3.sac", "stable_baselines3", "SAC"),
    ("stable_baselines3.td3", "stable_baselines3", "TD3"),
)
#: loading only predicts: schedules saved by another SB3 version need not deserialise
CUSTOM_OBJECTS = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": lambda _: 0.0}


class SB3Agent:
    """``model.predict`` over a batch of envs (observations normalised first by ``vecnorm``)."""

    def __init__(self, model, vecnorm=None, deterministic: bool = True):
        self.model, self.vecnorm, self.deterministic = model, vecnorm, bool(deterministic)
        self.recurrent = hasattr(model.policy, "lstm_actor")
        self.n, self.state = 0, None
        self.episode_start = np.ones(0, dtype=bool)

    def reset(self, n_envs_or_mask) -> None:
        mask = restart_mask(n_envs_or_mask)
        if mask is not None:
            self.episode_start[mask] = True  # RecurrentPPO zeroes those envs' LSTM states
            return
        self.n, self.state = int(n_envs_or_mask), None
        self.episode_start = np.ones(self.n, dtype=bool)

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self.vecnorm is not None:
            obs = self.vecnorm.normalize_obs(obs)
        if self.recurrent:
            act, self.state = self.model.predict(
                obs, state=self.state, episode_start=self.episode_start,
                deterministic=self.deterministic,
            )  # fmt: skip
        else:
            act, _ = self.model.predict(obs, deterministic=self.deterministic)
        self.episode_start[:] = False
        return act

    def memory(self) -> np.ndarray | None:
        """RecurrentPPO's actor (h, c) after the last step, [N, 2 · layers · hidden]."""
        if not self.recurrent or self.state is None:
            return None
        return np.concatenate([s.transpose(1, 0, 2).reshape(self.n, -1) for s in self.state], -1)


def algorithm_class(path: Path, who: str):
    """The SB3 algorithm class that saved ``path`` (from its policy class's module)."""
    try:
        data = json.loads(zipfile.ZipFile(path).read("data"))
        module = str(data["policy_class"]["__module__"])
    except (OSError, KeyError, ValueError, TypeError, zipfile.BadZipFile) as e:
        raise EpistrapError(f"{who}: not a Stable-Baselines3 model zip ({e})") from None
    package, name = next(
        ((p, n) for prefix, p, n in ALGORITHMS if module.startswith(prefix)),
        ("stable_baselines3", "PPO" if "clip_range" in data else "A2C"),
    )
    if name in ("PPO", "A2C") and not module.startswith("stable_baselines3.common"):
        raise EpistrapError(f"{who}: unsupported policy class module {module}")
    try:
        mod = importlib.import_module(package)
    except ImportError:
        pip = package.replace("_", "-")
        raise EpistrapError(f"{who}: {name} needs {pip} (pip install {pip})") from None
    return getattr(mod, name)


def vecnormalize_path(model: Path, named: str | None) -> Path | None:
    """The VecNormalize statistics: ``named`` ("none": no file), else one found beside it."""
    if named is not None:
        return None if named == "none" else Path(named).expanduser()
    for cand in (model.parent / "vecnormalize.pkl", model.with_suffix("") / "vecnormalize.pkl"):
        if cand.is_file():
            return cand
    return None


def load_vecnormalize(path: Path, env: EnvInfo, who: str):
    try:
        with open(path, "rb") as f:
            vn = pickle.load(f)
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError) as e:
        raise EpistrapError(f"{who}: cannot read VecNormalize statistics {path} ({e})") from None
    if not callable(getattr(vn, "normalize_obs", None)):
        raise EpistrapError(f"{who}: {path} holds a {type(vn).__name__}, not VecNormalize")
    if tuple(vn.observation_space.shape) != env.obs_shape:
        raise shape_error(f"{who} ({path.name})", vn.observation_space.shape, env.act_shape, env)
    vn.training = False
    return vn


def load(rest: str, env: EnvInfo, deterministic: bool = True) -> LoadedAgent:
    """``rest`` of ``sb3:MODEL.zip[+STATS.pkl|+none]`` -> the agent, ``sb3-<sha1 prefix>``."""
    from epistrap.paths import file_sha1

    model_s, sep, named = rest.partition("+")
    path, who = Path(model_s).expanduser(), f"agent_source=sb3:{rest}"
    if not path.is_file():
        raise EpistrapError(f"{who}: no such file {path}")
    cls = algorithm_class(path, who)
    model = cls.load(path, device="cpu", custom_objects=CUSTOM_OBJECTS)
    obs_shape, act_shape = model.observation_space.shape, model.action_space.shape
    if tuple(obs_shape or ()) != env.obs_shape or tuple(act_shape or ()) != env.act_shape:
        raise shape_error(f"{who} ({cls.__name__})", obs_shape, act_shape, env)
    stats = vecnormalize_path(path, named if sep else None)
    if stats is not None and not stats.is_file():
        raise EpistrapError(f"{who}: no such VecNormalize file {stats}")
    vecnorm = load_vecnormalize(stats, env, who) if stats is not None else None
    sha = file_sha1(path)
    key = f"sb3:{cls.__name__}:{sha}:{file_sha1(stats) if stats is not None else 'none'}"
    source = f"sb3:{path}" + (f"+{stats}" if stats is not None else "")
    return LoadedAgent(SB3Agent(model, vecnorm, deterministic), f"sb3-{sha[:8]}", key, source)
