"""κ pre-training for ``evaluate`` (paper Sec. 2.2, App. B step 1) and its disk cache.

The estimator is fitted on T_pre nominal (C1) transitions of the agent being evaluated, then
frozen. It depends on the agent, the env, the κ config, the seed and greedy/sampled actions only
— not on the stressor — so the jobs of a sweep that share a seed share one fit.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf

from epistrap.envs import make_env
from epistrap.kappa import make_estimator
from epistrap.kappa.registry import estimator_from_state_dict
from epistrap.paths import file_sha1
from epistrap.utils import atomic_torch_save

KAPPA_CACHE_VERSION = 1  # bump when pre-training changes what it produces
PRETRAIN_SEED_OFFSET = 1_000_003  # baseline episodes never share a seed with evaluation episodes


def pretrain_agent(agent):
    """A protocol agent (:mod:`epistrap.policy.protocol`); the older argument, a runner factory
    ``n -> PolicyRunner``, is wrapped into one."""
    from epistrap.policy.protocol import is_agent

    if is_agent(agent):
        return agent
    from epistrap.policy.adapters.checkpoint import RunnerAgent

    return RunnerAgent(lambda n, **_: agent(n))


def pretrain_kappa(kappa_cfg, env_cfg, agent, obs_dim: int, act_dim: int, seed: int):
    """Fit and freeze the ensemble on T_pre nominal transitions of the agent being evaluated
    (``agent``: a protocol agent, rolled out in one env: ``reset(1)`` at each episode start)."""
    from epistrap.policy.protocol import act_batch

    est = make_estimator(kappa_cfg, obs_dim, act_dim)
    if est is None:
        return None
    t_pre = int(kappa_cfg.t_pre)
    obs_eps, act_eps, n, k = [], [], 0, 0
    env, agent = make_env(env_cfg, None), pretrain_agent(agent)
    while n < t_pre:
        agent.reset(1)
        obs, _ = env.reset(seed=PRETRAIN_SEED_OFFSET + seed * 101 + k)
        o, a = [obs], []
        done = False
        while not done and n + len(a) < t_pre:
            act = act_batch(agent, obs[None], act_dim)[0]
            obs, _, term, trunc, _ = env.step(act)
            o.append(obs)
            a.append(act)
            done = term or trunc
        obs_eps.append(np.array(o))
        act_eps.append(np.array(a))
        n += len(a)
        k += 1
    env.close()
    est.pretrain(obs_eps, act_eps)
    return est


def kappa_cache_dir(setting: str | None) -> Path | None:
    """``kappa_cache``: auto = $EPISTRAP_CACHE_DIR/kappa or ~/.cache/epistrap/kappa; none = off."""
    if setting in (None, "", "none"):
        return None
    if setting == "auto":
        return (
            Path(os.environ.get("EPISTRAP_CACHE_DIR", Path.home() / ".cache" / "epistrap"))
            / "kappa"
        )
    return Path(setting)


def cached_pretrain_kappa(cfg, agent_key, agent, obs_dim: int, act_dim: int, memo=None):
    """:func:`pretrain_kappa`, cached on disk. ``agent_key``: the agent's identity in the cache
    key (a checkpoint path: its file's sha1; a string: as given; None: no cache, status "off").
    The pre-trained estimator depends on the agent, the env, the κ config, the seed and
    greedy/sampled actions only — not on the stressor — so the jobs of a sweep that share a
    seed share one fit (a paper sweep fits 4 per agent, not 120).
    A hit also restores torch's RNG state as the fit left it, so what follows is unchanged.
    ``memo``: a dict kept by a sweep worker; jobs with one key then get the *same* estimator
    object (never stepped itself: the evaluator steps clones), so their κ can share a call.
    Returns (estimator, "hit" | "miss" | "off")."""
    cache = kappa_cache_dir(cfg.get("kappa_cache", "auto"))
    if cache is None or cfg.kappa.name == "none" or agent_key is None:
        return pretrain_kappa(cfg.kappa, cfg.env, agent, obs_dim, act_dim, int(cfg.seed)), "off"
    key_src = json.dumps(
        {
            "v": KAPPA_CACHE_VERSION,
            "ckpt": agent_key if isinstance(agent_key, str) else file_sha1(agent_key),
            "env": OmegaConf.to_container(cfg.env, resolve=True),
            "kappa": OmegaConf.to_container(cfg.kappa, resolve=True),
            "seed": int(cfg.seed),
            "deterministic": bool(cfg.deterministic),
            "rng": torch.get_rng_state().sum().item(),
        },
        sort_keys=True,
    )
    if memo is not None and key_src in memo:
        est, rng_after = memo[key_src]
        torch.set_rng_state(rng_after)
        return est, "hit"
    est, status = _load_or_fit(cfg, cache, key_src, agent, obs_dim, act_dim)
    if memo is not None:
        memo[key_src] = (est, torch.get_rng_state())
    return est, status


def _load_or_fit(cfg, cache: Path, key_src: str, agent, obs_dim: int, act_dim: int):
    path = cache / f"{hashlib.sha1(key_src.encode()).hexdigest()[:20]}.pt"
    if path.exists():
        try:
            entry = torch.load(path, weights_only=True)
            est = estimator_from_state_dict(entry["estimator"])
            torch.set_rng_state(entry["rng_after"])
            return est, "hit"
        except Exception:  # a damaged or foreign file: fit again and overwrite it
            pass
    est = pretrain_kappa(cfg.kappa, cfg.env, agent, obs_dim, act_dim, int(cfg.seed))
    try:
        cache.mkdir(parents=True, exist_ok=True)
        atomic_torch_save(
            {"estimator": est.state_dict(), "rng_after": torch.get_rng_state(), "key": key_src},
            path,
        )
    except OSError:  # a read-only home must not fail an evaluation
        pass
    return est, "miss"
