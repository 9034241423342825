"""`epistrap evaluate`: a checkpoint under C1-C4 of one configuration, with kappa traced.

1. Load the agent: a checkpoint's actor (observation normaliser inside), or any agent of the
   protocol (``agent_source=``, docs/protocol.md), and check the env's spaces.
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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch
from omegaconf import DictConfig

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
from epistrap.policy.adapters import checkpoint as checkpoint_adapter
from epistrap.policy.adapters import load_source
from epistrap.policy.load import ORACLE_SUFFIX
from epistrap.policy.protocol import EnvInfo, LoadedAgent, check_agent, set_deterministic
from epistrap.regime import resolve_thresholds, validate_regime_config
from epistrap.utils import EpistrapError, atomic_write_csv, atomic_write_text
from epistrap.utils.versions import package_versions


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
    _validate_belief_kappa(cfg)
    return thresholds


def _validate_belief_kappa(cfg: DictConfig) -> None:
    """kappa.sigma_s / sigma_theta_source: known values, and a belief to read them from."""
    k, has_belief = cfg.kappa, cfg.get("belief") is not None and cfg.belief.name != "none"
    for key, allowed in (("sigma_s", ("told", "measured")),
                         ("sigma_theta_source", ("ensemble", "belief"))):  # fmt: skip
        value = k.get(key, allowed[0])
        if value not in allowed:
            raise EpistrapError(f"kappa.{key}={value!r}: expected one of {', '.join(allowed)}")
        if value != allowed[0] and not has_belief:
            raise EpistrapError(
                f"kappa.{key}={value}: reads the belief over θ; add belief=walker2d (or another)"
            )


def check_label(cfg: DictConfig) -> str | None:
    """``agent_label`` (None when unset); a one-line error for an unusable name."""
    label = cfg.get("agent_label")
    if label is not None and (not str(label).strip() or any(ch in str(label) for ch in ",/ ")):
        raise EpistrapError(
            f"agent_label={label!r}: expected a non-empty name without commas, slashes or spaces"
        )
    return None if label is None else str(label)


def agent_identity(cfg: DictConfig) -> tuple[Path, str]:
    """(checkpoint path, agent id for the files' ``agent`` column; ``agent_label`` overrides)."""
    ckpt_path, agent_id = resolve_checkpoint(cfg.checkpoint)
    return ckpt_path, check_label(cfg) or agent_id


@dataclass
class EvaluatedAgent:
    """The agent of one evaluation: ``policy`` is what the driver steps (a checkpoint's
    :class:`~epistrap.policy.load.Policy`, else the protocol agent itself), ``loaded.agent``
    what κ pre-training rolls out."""

    policy: object
    loaded: LoadedAgent
    frames: int | None
    trained: dict


def python_agent_id(agent) -> str:
    """The default id of an agent object handed over from Python (``epistrap.api``)."""
    name = getattr(agent, "agent_id", None) or f"python-{type(agent).__name__}"
    return "".join(ch if ch.isalnum() or ch in "-_.@" else "-" for ch in str(name))


def load_evaluated_agent(cfg: DictConfig, env: EnvInfo, agent=None) -> EvaluatedAgent:
    """``checkpoint=`` (default), ``agent_source=`` or an agent object (never cached); the id
    is ``agent_label`` where given. Both keys at once are a one-line error."""
    source, det, label = cfg.get("agent_source"), bool(cfg.deterministic), check_label(cfg)
    checkpoint = cfg.checkpoint
    if source is not None and str(source).startswith("checkpoint:"):  # one sweep axis for all
        source, checkpoint = None, str(source).partition(":")[2]
        if cfg.checkpoint is not None:
            raise EpistrapError(
                f"agent_source={cfg.agent_source} and checkpoint={cfg.checkpoint}: give one"
            )
    if source is not None and cfg.checkpoint is not None:
        raise EpistrapError(
            f"agent_source={source} and checkpoint={cfg.checkpoint}: give one of them"
        )
    if cfg.get("oracle_theta", False) and (agent is not None or source is not None):
        raise EpistrapError(
            "oracle_theta=true evaluates an RMA teacher checkpoint (agent.belief_teacher) with "
            "the true θ: give it as checkpoint=, not as an agent object or agent_source="
        )
    if agent is not None:
        if source is not None or checkpoint is not None:
            raise EpistrapError(
                f"an agent object and {'agent_source' if source else 'checkpoint'}="
                f"{source or checkpoint}: give one of them"
            )
        check_agent(agent, "evaluate(agent=...)")
        loaded = LoadedAgent(agent, python_agent_id(agent), None, f"python:{type(agent).__name__}")
        ev = EvaluatedAgent(agent, loaded, None, {})
    elif source is None:
        oracle = bool(cfg.get("oracle_theta", False))
        loaded, policy = checkpoint_adapter.load(checkpoint, env, det, oracle_theta=oracle)
        ckpt = policy.ckpt
        ev = EvaluatedAgent(policy, loaded, int(ckpt["frames"]), trainer_evaluation_info(ckpt))
    else:
        loaded = load_source(str(source), env, det)
        ev = EvaluatedAgent(loaded.agent, loaded, None, {})
    set_deterministic(loaded.agent, det)
    loaded.agent_id = label or loaded.agent_id
    if cfg.get("oracle_theta", False) and not loaded.agent_id.endswith(ORACLE_SUFFIX):
        loaded.agent_id += ORACLE_SUFFIX  # a label never hides that it read the true θ
    return ev


def trainer_evaluation_info(ckpt: dict) -> dict:
    """The checkpoint's trainer hook (``evaluation_info``): λ, tuned α, ... for the logs."""
    import epistrap.rl.distil  # noqa: F401 (registers its trainer)
    import epistrap.rl.maxinfo  # noqa: F401 (registers its trainer)
    import epistrap.rl.sac  # noqa: F401 (registers its trainer)
    from epistrap.rl.trainer import trainer_class

    return trainer_class(ckpt["config"]["agent"]).evaluation_info(ckpt)


def evaluate_frames(
    cfg: DictConfig, run_dir: Path, agent=None
) -> tuple[dict, pd.DataFrame, pd.DataFrame]:
    """:func:`evaluate`, also handing back the episodes and trace frames it wrote; ``agent``: a
    protocol agent object to evaluate instead of ``checkpoint`` / ``agent_source``."""
    job = prepare_job(cfg, run_dir, agent)
    eps, trace, timing = run_conditions(
        cfg, job.agent.policy, progress=bool(cfg.progress), **job.run_kwargs()
    )
    return write_job(job, eps, trace, timing)


@dataclass
class PreparedJob:
    """One configuration, loaded and checked, ready to roll out (:func:`prepare_job`); a sweep
    worker rolls several out together (:mod:`epistrap.evaluate_batch`)."""

    cfg: DictConfig
    run_dir: Path
    agent: EvaluatedAgent
    estimator: Any
    cache_status: str
    belief: Any
    thresholds: tuple[float, float]
    obs_dim: int
    t_start: float
    t_pretrain: float
    #: torch's RNG state when preparation ended: where a lone rollout would start from
    rng_state: Any = None

    def run_kwargs(self) -> dict:
        """The keyword arguments of :func:`run_conditions` (and of ``Evaluation``)."""
        cfg, (tau_low, tau_high) = self.cfg, self.thresholds
        return dict(conditions=list(cfg.conditions), episodes=int(cfg.episodes),
                    estimator=self.estimator, trace_episodes=int(cfg.trace_episodes),
                    tau_low=tau_low, tau_high=tau_high, trained=self.agent.trained,
                    belief=self.belief)  # fmt: skip


def prepare_job(cfg: DictConfig, run_dir: Path, agent=None, kappa_memo=None) -> PreparedJob:
    """Validate ``cfg``, load the agent, pre-train (or read the cache of) κ (``kappa_memo``: a
    sweep worker's estimators by cache key) and load the belief."""
    t_start = time.perf_counter()
    torch.set_num_threads(1)  # tiny batched nets: threads only add overhead (and fight sweep jobs)
    thresholds = validate_evaluate(cfg)
    torch.manual_seed(int(cfg.seed))  # deterministic=false samples actions: reproducible per seed
    probe = make_env(cfg.env, None)
    env = EnvInfo(str(cfg.env.gym_id), probe.observation_space, probe.action_space)
    probe.close()
    ev = load_evaluated_agent(cfg, env, agent)
    obs_dim, act_dim = env.obs_shape[0], env.act_shape[0]
    t_pre = time.perf_counter()
    estimator, cache_status = cached_pretrain_kappa(
        cfg, ev.loaded.cache_key, ev.loaded.agent, obs_dim, act_dim, memo=kappa_memo
    )
    t_pre = time.perf_counter() - t_pre
    belief = _load_belief(cfg, obs_dim)
    return PreparedJob(cfg, Path(run_dir), ev, estimator, cache_status, belief, thresholds,
                       obs_dim, t_start, t_pre, torch.get_rng_state())  # fmt: skip


def write_job(job: PreparedJob, eps: pd.DataFrame, trace: pd.DataFrame, timing: dict,
              wall_s: float | None = None) -> tuple[dict, pd.DataFrame, pd.DataFrame]:  # fmt: skip
    """Write a rolled-out job's episodes.csv, trace.csv and summary.json (each atomically);
    ``wall_s``: the job's own seconds before writing when it shared a rollout (default: all
    since it started)."""
    t_write = time.perf_counter()
    cfg, run_dir, agent_id = job.cfg, job.run_dir, job.agent.loaded.agent_id
    timing.update(kappa_pretrain_s=job.t_pretrain, kappa_cache=job.cache_status)
    meta = _meta(cfg, agent_id)
    eps = pd.concat([pd.DataFrame([meta] * len(eps)), eps], axis=1)
    atomic_write_csv(eps, run_dir / "episodes.csv")
    trace.insert(0, "agent", agent_id)
    atomic_write_csv(trace, run_dir / "trace.csv")
    summary = _summary(cfg, meta, eps, trace, timing, job.estimator, job.agent,
                       thresholds=job.thresholds)  # fmt: skip
    now = time.perf_counter()
    summary["wall_s"] = now - job.t_start if wall_s is None else float(wall_s) + now - t_write
    atomic_write_text(run_dir / "summary.json", json.dumps(summary, indent=2, default=float))
    return summary, eps, trace


def _load_belief(cfg: DictConfig, obs_dim: int):
    """The belief ``belief=`` names (None for belief=none); one-line errors for another env."""
    if cfg.get("belief") is None or cfg.belief.name == "none":
        return None
    from epistrap.belief import load_belief

    return load_belief(cfg.belief, cfg.env, obs_dim)


def _meta(cfg: DictConfig, agent_id: str) -> dict:
    obs_name, dyn_name = half_names(cfg.stressor, cfg.env)
    return {
        "configuration_id": configuration_id(cfg),
        "agent": agent_id,
        "env": cfg.env.name,
        "observation_stressor": obs_name,
        "dynamics_stressor": dyn_name,
        "seed": int(cfg.seed),
        "suite": str(cfg.get("suite") or "none"),
    }


def _by_condition(eps: pd.DataFrame, column: str) -> dict:
    return {c: float(v) for c, v in eps.groupby("condition")[column].mean().items()}


def _summary(cfg, meta, eps, trace, timing, estimator, ev: EvaluatedAgent, *,
             thresholds) -> dict[str, Any]:  # fmt: skip
    """summary.json of one evaluation (``wall_s`` is added by the caller)."""
    st, (tau_low, tau_high), trained = cfg.stressor, thresholds, ev.trained
    is_ckpt = ev.frames is not None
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
        "checkpoint": ev.loaded.source if is_ckpt else None,
        "checkpoint_frames": ev.frames,
        "agent_source": None if is_ckpt else ev.loaded.source,
        "oracle_theta": bool(cfg.get("oracle_theta", False)),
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
        "versions": package_versions(),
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
