"""`epistrap evaluate`: a checkpoint under C1-C4 of one configuration, with kappa traced.

1. Load the actor (observation normaliser inside) and check the env's observation size.
2. kappa pre-training (paper Sec. 2.2, App. B step 1): roll out the agent on nominal C1 for
   T_pre transitions, fit the bootstrapped ensemble, freeze it, record mu0 / sigma0.
3. Run every condition x episode in one batch of envs (:mod:`epistrap.evaluation`: a driver and
   metric objects); episode e resets with the same seed under every condition (paired:
   identical initial states), so C1..C4 differ only by stressor.
4. Per step: sigma_theta, sigma_s, kappa = sigma_theta + sigma_s, regime (Low/Transition/High).
Only the evaluator reads ``info["privileged"]``: forward velocity, falls, true θ.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch
from omegaconf import DictConfig

from epistrap.agents.rollout import PolicyRunner, load_actor
from epistrap.contracts import CONDITIONS
from epistrap.envs import configuration_id, half_names, make_env, validate_stressor
from epistrap.evaluation import episode_seed, run_conditions  # noqa: F401 (re-exported)
from epistrap.evaluation.metrics import RECOVERY_STEPS  # noqa: F401 (re-exported)
from epistrap.kappa.estimator import validate_kappa_config
from epistrap.kappa_pretrain import (  # noqa: F401 (re-exported)
    cached_pretrain_kappa,
    kappa_cache_dir,
    pretrain_kappa,
)
from epistrap.paths import resolve_checkpoint
from epistrap.regime import resolve_thresholds, validate_regime_config
from epistrap.utils import EpistrapError, atomic_write_csv, atomic_write_text


def evaluate(cfg: DictConfig, run_dir: Path) -> dict:
    """Run and write one configuration (episodes.csv, trace.csv, summary.json); the summary."""
    return evaluate_frames(cfg, run_dir)[0]


def validate_evaluate(cfg: DictConfig) -> tuple[float, float]:
    """One-line errors for bad values before anything runs; the resolved (τ_low, τ_high)."""
    validate_stressor(cfg.stressor, cfg.env)
    validate_kappa_config(cfg.kappa)  # before any rollout: a bad value fails in one line, early
    validate_regime_config(cfg.regime)
    thresholds = resolve_thresholds(cfg.regime, cfg.env)
    if not cfg.conditions or len(set(cfg.conditions)) != len(cfg.conditions):
        raise EpistrapError(
            f"conditions={list(cfg.conditions)}: need a non-empty list without repeats"
        )
    for c in cfg.conditions:
        if c not in CONDITIONS:
            raise EpistrapError(
                f"conditions contains {c!r}: expected a subset of {', '.join(CONDITIONS)}"
            )
    if int(cfg.seed) < 0:
        raise EpistrapError(f"seed={cfg.seed}: must be >= 0")
    if int(cfg.episodes) < 1:
        raise EpistrapError(f"episodes={cfg.episodes}: must be >= 1")
    return thresholds


def agent_identity(cfg: DictConfig) -> tuple[Path, str]:
    """(checkpoint path, agent id for the files' ``agent`` column; ``agent_label`` overrides)."""
    ckpt_path, agent_id = resolve_checkpoint(cfg.checkpoint)
    label = cfg.get("agent_label")
    if label is not None:
        if not str(label).strip() or any(ch in str(label) for ch in ",/ "):
            raise EpistrapError(
                f"agent_label={label!r}: expected a non-empty name without commas, slashes "
                "or spaces"
            )
        agent_id = str(label)
    return ckpt_path, agent_id


def trainer_evaluation_info(ckpt: dict) -> dict:
    """The checkpoint's trainer hook (``evaluation_info``): λ, tuned α, ... for the logs."""
    import epistrap.agents.maxinfo  # noqa: F401 (registers its trainer)
    from epistrap.agents.trainer import trainer_class

    return trainer_class(ckpt["config"]["agent"]).evaluation_info(ckpt)


def evaluate_frames(cfg: DictConfig, run_dir: Path) -> tuple[dict, pd.DataFrame, pd.DataFrame]:
    """:func:`evaluate`, also handing back the episodes and trace frames it wrote."""
    t_start = time.perf_counter()
    torch.set_num_threads(1)  # tiny batched nets: threads only add overhead (and fight sweep jobs)
    run_dir = Path(run_dir)
    tau_low, tau_high = validate_evaluate(cfg)
    torch.manual_seed(int(cfg.seed))  # deterministic=false samples actions: reproducible per seed
    ckpt_path, agent_id = agent_identity(cfg)
    probe = make_env(cfg.env, None)
    obs_dim, act_dim = probe.observation_space.shape[0], probe.action_space.shape[0]
    probe.close()
    actor, _, ckpt = load_actor(ckpt_path, obs_dim, cfg.env.gym_id)

    def runner_factory(n):
        return PolicyRunner(actor, n, deterministic=bool(cfg.deterministic))

    t_pre = time.perf_counter()
    estimator, cache_status = cached_pretrain_kappa(
        cfg, ckpt_path, runner_factory, obs_dim, act_dim
    )
    t_pre = time.perf_counter() - t_pre
    trained = trainer_evaluation_info(ckpt)
    eps, trace, timing = run_conditions(
        cfg, actor, conditions=list(cfg.conditions), episodes=int(cfg.episodes),
        estimator=estimator, trace_episodes=int(cfg.trace_episodes), tau_low=tau_low,
        tau_high=tau_high, progress=bool(cfg.progress), trained=trained,
    )  # fmt: skip
    timing.update(kappa_pretrain_s=t_pre, kappa_cache=cache_status)
    meta = _meta(cfg, agent_id)
    eps = pd.concat([pd.DataFrame([meta] * len(eps)), eps], axis=1)
    atomic_write_csv(eps, run_dir / "episodes.csv")
    trace.insert(0, "agent", agent_id)
    atomic_write_csv(trace, run_dir / "trace.csv")
    summary = _summary(cfg, meta, eps, trace, timing, estimator, trained,
                       ckpt_path=ckpt_path, ckpt_frames=int(ckpt["frames"]),
                       thresholds=(tau_low, tau_high))  # fmt: skip
    summary["wall_s"] = time.perf_counter() - t_start
    atomic_write_text(run_dir / "summary.json", json.dumps(summary, indent=2, default=float))
    return summary, eps, trace


def _meta(cfg: DictConfig, agent_id: str) -> dict:
    obs_name, dyn_name = half_names(cfg.stressor, cfg.env)
    return {
        "configuration_id": configuration_id(cfg),
        "agent": agent_id,
        "env": cfg.env.name,
        "observation_stressor": obs_name,
        "dynamics_stressor": dyn_name,
        "seed": int(cfg.seed),
    }


def _by_condition(eps: pd.DataFrame, column: str) -> dict:
    return {c: float(v) for c, v in eps.groupby("condition")[column].mean().items()}


def _summary(cfg, meta, eps, trace, timing, estimator, trained, *, ckpt_path, ckpt_frames,
             thresholds) -> dict[str, Any]:  # fmt: skip
    """summary.json of one evaluation (``wall_s`` is added by the caller)."""
    st, (tau_low, tau_high) = cfg.stressor, thresholds
    onset = int(st.onset) if st is not None else 0
    epistemic_gap = timing.pop("epistemic_gap")
    validity = None
    if estimator is not None:
        validity = _validity(trace, meta["configuration_id"], onset, tau_low, tau_high)
    return {
        "status": "ok",
        **meta,
        "onset": onset,
        "tau_low": tau_low,
        "tau_high": tau_high,
        "checkpoint": str(ckpt_path),
        "checkpoint_frames": ckpt_frames,
        "episodes": int(cfg.episodes),
        "kappa": cfg.kappa.name,
        "mse_dims": cfg.kappa.mse_dims,
        **(estimator.summary() if estimator is not None else {"mu0": None, "sigma0": None}),
        "R": _by_condition(eps, "return"),
        "kappa_mean_post_onset": _by_condition(eps, "kappa_mean_post_onset"),
        "sigma_s_post_onset": _by_condition(eps, "sigma_s_post_onset"),
        "fell_frac": _by_condition(eps, "fell"),
        "kappa_validity": validity,
        "regime": cfg.regime.name,
        "lambda": float(trained.get("lambda", np.nan)),
        "cost_per_1000": _by_condition(eps, "cost_per_1000"),
        "epistemic_gap": epistemic_gap,
        "timing": timing,
    }


def _validity(trace: pd.DataFrame, cid: str, onset: int, tau_low: float, tau_high: float) -> dict:
    """κ validity of the traced episodes (``epistrap.analysis.validity``): per stressed condition
    AUROC vs C1, median detection delay, detection rate; C1 false alarms."""
    from epistrap.analysis.validity import kappa_validity

    meta = pd.DataFrame(
        [dict(configuration_id=cid, onset=onset, tau_low=tau_low, tau_high=tau_high)]
    )
    v = kappa_validity(trace.assign(configuration_id=cid), meta)
    if v.empty:
        return {}
    cols = ["auroc", "median_delay", "detection_rate"] + [
        c for c in ("cusum_auroc", "cusum_median_delay") if c in v
    ]
    out = {r["condition"]: {c: float(r[c]) for c in cols} for _, r in v.iterrows()}
    first = v.iloc[0]
    out["C1_false_alarms"] = {
        k: float(first[k])
        for k in (
            "c1_frac_above_low",
            "c1_frac_above_high",
            "c1_alarms_per_1000",
            "c1_cusum_alarms_per_1000",
        )
        if k in v
    }
    return out


def print_summary(summary: dict, run_dir: Path) -> None:
    nan = float("nan")
    print(
        f"epistrap evaluate: {summary['configuration_id']}  "
        f"({summary['episodes']} paired episodes/condition)"
    )
    for c in summary["R"]:
        print(
            f"  {c}: return {summary['R'][c]:8.1f}   "
            f"kappa(post-onset) {summary['kappa_mean_post_onset'].get(c, nan):.3f}   "
            f"sigma_s {summary['sigma_s_post_onset'].get(c, nan):.4f}   "
            f"fell {summary['fell_frac'][c]:.0%}"
        )
    print(f"  -> {run_dir}/episodes.csv, trace.csv, summary.json")
