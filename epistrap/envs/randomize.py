"""Training under randomised stressors (``epistrap train +randomize=single|joint``).

Each training episode of env ``i`` draws its own stressor: which halves are on, one perturbation
kind per active half with its parameter uniform in a range, and the onset. The draw is a pure
function of ``(seed, env index, episode index)`` (:meth:`StressorSampler.sample`), so the env
that applies it and the trainer that records it (``train_episodes.csv``) never need to talk:
the trainer counts each env's finished episodes and asks the sampler for the same draw.

- ``single``: none / observation half only / dynamics half only, never both, with
  probabilities ``1 - p_observation - p_dynamics``, ``p_observation``, ``p_dynamics``;
- ``joint``: each half on independently (``p_observation``, ``p_dynamics``), so both happen too.

:class:`RandomizedStressorEnv` rebuilds the wrapper stack over one base env at every reset
(after the previous stack put the nominal model back), below the agent-side ``StripPrivileged``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np

from epistrap.envs.perturbations import HALVES, lookup
from epistrap.utils import EpistrapError
from epistrap.utils.config import get

MODES = ("single", "joint")
INT_PARAMS = ("n", "steps")  # sampled as integers, both ends included
RANGED_PARAMS = ("n", "std", "prob", "steps", "scale")


def _plain(cfg: Any) -> Any:
    try:
        from omegaconf import OmegaConf

        if OmegaConf.is_config(cfg):
            return OmegaConf.to_container(cfg, resolve=True)
    except ImportError:  # pragma: no cover
        pass
    return cfg


def with_schema(rcfg: Any) -> Any:
    """``rcfg`` over :class:`~epistrap.config.RandomizeConfig`: a hand-built dict (tests, user
    code) gets the schema's defaults (a choice's ``weight``, ``ranges``, ...), so they live in
    one place and readers below need none of their own."""
    from omegaconf import OmegaConf

    from epistrap.config import RandomizeConfig

    return OmegaConf.merge(OmegaConf.structured(RandomizeConfig), rcfg)


def validate_randomize(rcfg: Any, env_cfg: Any) -> None:
    """One-line EpistrapError naming the bad value (before any env is built)."""
    from epistrap.envs.make import make_base_env

    rcfg = with_schema(rcfg)
    p_obs, p_dyn = _check_mode_and_probabilities(rcfg)
    probe = make_base_env(
        env_cfg
    )  # obs dim and MuJoCo model: bodies, actuators, dims are checked too
    obs_dim, model = probe.observation_space.shape[0], probe.unwrapped.model
    onset = list(get(rcfg, "onset"))
    if len(onset) != 2 or int(onset[0]) > int(onset[1]) or int(onset[0]) < 0:
        raise EpistrapError(f"randomize.onset={onset}: need [low, high] with 0 <= low <= high")
    p_zero = float(get(rcfg, "p_onset_zero"))
    if not 0.0 <= p_zero <= 1.0:
        raise EpistrapError(f"randomize.p_onset_zero={p_zero}: probability must be in [0, 1]")
    for half in HALVES:
        choices = list(get(rcfg, half) or [])
        p_half = p_obs if half == "observation" else p_dyn
        if not choices and p_half > 0:
            raise EpistrapError(
                f"randomize.{half} is empty but randomize.p_{half}="
                f"{p_half}: give at least one perturbation"
            )
        for i, c in enumerate(choices):
            _check_choice(c, half, f"randomize.{half}.{i}", env_cfg, obs_dim, model)


def _check_mode_and_probabilities(rcfg: Any) -> tuple[float, float]:
    mode = get(rcfg, "mode")
    if mode not in MODES:
        raise EpistrapError(f"randomize.mode={mode!r}: expected one of {', '.join(MODES)}")
    p_obs, p_dyn = float(get(rcfg, "p_observation")), float(get(rcfg, "p_dynamics"))
    for key, p in (("p_observation", p_obs), ("p_dynamics", p_dyn)):
        if not 0.0 <= p <= 1.0:
            raise EpistrapError(f"randomize.{key}={p}: probability must be in [0, 1]")
    if mode == "single" and p_obs + p_dyn > 1.0 + 1e-9:
        raise EpistrapError(
            f"randomize.p_observation + p_dynamics = {p_obs + p_dyn:g}: must be <= 1 in single mode"
        )
    return p_obs, p_dyn


def _check_ranges(c: Any, key: str) -> None:
    ranges = get(c, "ranges") or {}
    for name, rng in ranges.items():
        rng = list(rng)
        if len(rng) != 2 or float(rng[0]) > float(rng[1]):
            raise EpistrapError(f"{key}.ranges.{name}={rng}: need [low, high] with low <= high")
    for name in ranges:
        if name not in RANGED_PARAMS:
            raise EpistrapError(
                f"{key}.ranges.{name}: not a sampled parameter (one of {', '.join(RANGED_PARAMS)})"
            )


def _check_choice(c: Any, half: str, key: str, env_cfg: Any, obs_dim: int, model) -> None:
    """One perturbation a half may draw: its kind, weight, ranges, and both ends of every range
    as a perturbation of this env."""
    from epistrap.envs.make import validate_stressor

    lookup(c, half, key)
    if float(get(c, "weight")) <= 0:
        raise EpistrapError(f"{key}.weight={get(c, 'weight')}: must be > 0")
    _check_ranges(c, key)
    for end in (0, 1):  # both ends must be valid perturbations of this env
        p = _draw(c, end)
        try:
            entry = lookup(p, half, key)
            entry.describe(p, env_cfg)
        except (TypeError, ValueError):
            raise EpistrapError(
                f"{key}: kind {get(c, 'kind')!r} needs a range (or value) for its "
                "parameter, e.g. ranges: {scale: [0.5, 2.0]}"
            ) from None
        validate_stressor({"onset": 0, half: [p], "condition": "C4"}, env_cfg, obs_dim, model)


def _draw(
    choice: Mapping, end: int | None, rng: np.random.Generator | None = None
) -> dict[str, Any]:
    """One perturbation config: fixed fields of ``choice`` plus each ranged parameter (its
    ``end`` 0/1 for validation, else uniform from ``rng``)."""
    p = {k: v for k, v in choice.items() if k not in ("ranges", "weight")}
    for name, (lo, hi) in (choice["ranges"] or {}).items():
        if end is not None:
            value = (lo, hi)[end]
        elif name in INT_PARAMS:
            value = int(rng.integers(int(lo), int(hi) + 1))
        else:
            value = float(rng.uniform(float(lo), float(hi)))
        p[name] = int(value) if name in INT_PARAMS else float(value)
    return p


class StressorSampler:
    """``sample(env_index, episode)`` -> a stressor config (plain dict with ``condition``)."""

    def __init__(self, rcfg: Any, env_cfg: Any, seed: int):
        self.cfg, self.env_cfg = _plain(with_schema(rcfg)), _plain(env_cfg)
        self.seed = int(seed)

    def _pick(self, half: str, rng: np.random.Generator) -> list[dict[str, Any]]:
        choices = list(self.cfg[half] or [])
        w = np.array([float(c["weight"]) for c in choices])
        return [_draw(choices[int(rng.choice(len(choices), p=w / w.sum()))], None, rng)]

    def sample(self, env_index: int, episode: int) -> dict[str, Any]:
        rng = np.random.default_rng([self.seed, int(env_index), int(episode)])
        p_obs, p_dyn = float(self.cfg["p_observation"]), float(self.cfg["p_dynamics"])
        if self.cfg["mode"] == "single":
            pick = rng.choice(3, p=[max(0.0, 1.0 - p_obs - p_dyn), p_obs, p_dyn])
            obs_on, dyn_on = pick == 1, pick == 2
        else:
            obs_on, dyn_on = rng.random() < p_obs, rng.random() < p_dyn
        lo, hi = (int(x) for x in self.cfg["onset"])
        onset = int(rng.integers(lo, hi + 1))
        p_zero = float(self.cfg["p_onset_zero"])
        if p_zero > 0 and rng.random() < p_zero:  # no extra draw at 0: older runs' draws stay
            onset = 0
        from epistrap.envs.make import condition_of

        condition = condition_of(obs_on, dyn_on)
        return {
            "name": "randomized",
            "onset": onset,
            "condition": condition,
            "observation": self._pick("observation", rng) if obs_on else [],
            "dynamics": self._pick("dynamics", rng) if dyn_on else [],
        }


class RandomizedStressorEnv(gym.Wrapper):
    """A base env whose stressor is redrawn at every reset (episode k of env ``env_index`` gets
    ``sampler.sample(env_index, k)``). The index counts *finished* episodes (terminated or
    truncated): a reset that interrupts an episode (TorchRL's spec-probing rollouts at env
    construction do) redraws the same k, so the trainer, which counts ``done`` flags, agrees."""

    def __init__(self, base: gym.Env, env_cfg: Any, sampler: StressorSampler, env_index: int):
        from epistrap.envs import stressors as S

        super().__init__(S.PrivilegedChannel(base, 0))
        self.base, self.env_cfg, self.sampler, self.env_index = (
            base,
            _plain(env_cfg),
            sampler,
            int(env_index),
        )
        self.episode, self._ended = -1, True
        self.current: dict[str, Any] | None = None

    def _restore_nominal(self) -> None:
        from epistrap.envs.stressors import _DynamicsStressor

        env = self.env
        while env is not self.base:
            if isinstance(env, _DynamicsStressor) and env._written != 0.0:
                env.apply_level(0.0)
                env._written = 0.0
            env = env.env

    def reset(self, *, seed=None, options=None):
        from epistrap.envs.make import wrap_stressor

        self._restore_nominal()
        if self._ended:
            self.episode += 1
        self._ended = False
        self.current = self.sampler.sample(self.env_index, self.episode)
        self.env = wrap_stressor(self.base, self.current, self.env_cfg, self.current["condition"])
        self._seed_stressor_rngs()
        return self.env.reset(seed=seed, options=options)

    def _seed_stressor_rngs(self) -> None:
        """Noise / drop draws of this episode from (seed, env, episode): reproducible without
        reseeding the base env (a reset seed is only given on the first reset)."""
        env, k = self.env, 0
        while env is not self.base:
            if hasattr(env, "_rng"):
                env._rng = np.random.default_rng(
                    [self.sampler.seed, self.env_index, self.episode, k]
                )
                k += 1
            env = env.env

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._ended = bool(terminated or truncated)
        return obs, reward, terminated, truncated, info
