"""`epistrap evaluate`: a checkpoint under C1-C4 of one configuration, with kappa traced.

1. Load the actor (observation normaliser inside) and check the env's observation size.
2. kappa pre-training (paper Sec. 2.2, App. B step 1): roll out the agent on nominal C1 for
   T_pre transitions, fit the bootstrapped ensemble, freeze it, record mu0 / sigma0.
3. Run every condition x episode in one batch of envs; episode e resets with the same seed
   under every condition (paired: identical initial states), so C1..C4 differ only by stressor.
4. Per step: sigma_theta, sigma_s, kappa = sigma_theta + sigma_s, regime (Low/Transition/High).
Only this module (the evaluator) reads ``info["privileged"]``: forward velocity and falls.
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
from tqdm.auto import tqdm

from epistrap.agents.rollout import PolicyRunner, load_actor
from epistrap.contracts import CONDITIONS, REGIME_NAMES, TRACE_WRITTEN
from epistrap.envs import (
    configuration_id,
    half_names,
    make_env,
    stressor_summary,
    validate_stressor,
)
from epistrap.kappa.estimator import validate_kappa_config
from epistrap.kappa_pretrain import cached_pretrain_kappa, kappa_cache_dir, pretrain_kappa  # noqa: F401 (re-exported)
from epistrap.paths import resolve_checkpoint
from epistrap.regime import resolve_thresholds, select_regime, validate_regime_config
from epistrap.utils import EpistrapError, atomic_write_csv, atomic_write_text

TRACE_COLUMNS = list(TRACE_WRITTEN)
RECOVERY_STEPS = 10  # κ must stay out of High this many steps to count as recovered


def episode_seed(seed: int, episode: int) -> int:
    return int(seed) * 10_007 + int(episode)


def run_conditions(
    cfg,
    actor,
    conditions,
    episodes: int,
    estimator,
    trace_episodes: int,
    tau_low: float,
    tau_high: float,
    progress: bool = True,
    lam: float = float("nan"),
    alpha_auto: float = float("nan"),
) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """Roll out |conditions| x episodes envs in lockstep. Returns (episodes, trace, timing).
    ``regime=adaptive`` acts on the previous step's regime (:mod:`epistrap.regime.adaptive`);
    every run also scores the risk cost, δ(κ) violations, κ's recovery from High and the
    actor memory's epistemic gap (:mod:`epistrap.analysis.probe`). ``lam``: the agent's
    trained λ, logged only; ``alpha_auto``: its tuned α under ``alpha_schedule=auto`` (logged
    instead of α(κ))."""
    from epistrap.analysis.probe import probe_gap, theta_matrix, window_gaps
    from epistrap.envs.risk import plain_risk, step_cost
    from epistrap.regime import schedules
    from epistrap.regime.adaptive import DISController

    env_cfg, st, rcfg = cfg.env, cfg.stressor, cfg.regime
    onset = int(st.onset) if st is not None else 0
    jobs = [(c, e) for c in conditions for e in range(episodes)]
    envs = [make_env(env_cfg, st, c) for c, _ in jobs]
    n = len(envs)
    obs_dim = envs[0].observation_space.shape[0]
    info_of = [stressor_summary(st, env_cfg, obs_dim, c) for c, _ in jobs]
    runner = PolicyRunner(
        actor,
        n,
        deterministic=bool(cfg.deterministic),
        seeds=[episode_seed(cfg.seed, e) for _, e in jobs],
    )  # paired action noise too
    groups: list[tuple] = []  # (env indices, estimator copy, masked-dims matrix, delays)
    if estimator is not None:
        # a frozen estimator: one streaming copy for all envs (per-env stressor description);
        # one that learns online: a copy per condition, so each adapts to its own dynamics
        keys = conditions if estimator.has_online_part else [None]
        for c in keys:
            idx = np.array([i for i, (cc, _) in enumerate(jobs) if c is None or cc == c])
            est_c = estimator.clone()
            est_c.reset(len(idx))
            masked = np.zeros((len(idx), obs_dim), dtype=bool)
            for row, i in enumerate(idx):
                masked[row, info_of[i]["masked_dims"]] = True
            groups.append((idx, est_c, masked, np.array([info_of[i]["delay_steps"] for i in idx])))
    dis_ctrl = None
    if rcfg.name == "adaptive":
        if estimator is None or not estimator.gives_info_gain:
            raise EpistrapError(
                f"regime=adaptive scores its candidate actions with an online ensemble: kappa={cfg.kappa.name} "
                "has none (give a kappa estimator with info gain, README: Adaptive agent)"
            )
        space = envs[0].action_space
        dis_ctrl = DISController(rcfg, space.low, space.high, seed=int(cfg.seed))
    regime_prev = np.zeros(n, dtype=np.int64)
    cost_sum, viol = np.zeros(n), np.zeros(n)
    dis_cnt = np.zeros(n)
    entered_high, recovered, calm = np.full(n, -1), np.full(n, -1), np.zeros(n, dtype=int)
    probe_h, probe_theta, probe_rows = [], [], []  # actor memory, true θ, (env, t) per alive step
    obs = np.stack(
        [
            env.reset(seed=episode_seed(cfg.seed, e))[0]
            for env, (_, e) in zip(envs, jobs, strict=False)
        ]
    )
    alive = np.ones(n, dtype=bool)
    ret, length, fell = np.zeros(n), np.zeros(n, dtype=int), np.zeros(n, dtype=bool)
    k_sum, k_cnt = np.zeros(n), np.zeros(n)
    st_sum, ss_sum = np.zeros(n), np.zeros(n)
    reg_cnt = np.zeros((n, 3))
    vx_sum = np.zeros(n)
    rough_sum, last_act = np.zeros(n), None  # step-to-step change of the policy's actions
    risk = plain_risk(env_cfg.risk)
    qpos, terminated = None, np.zeros(n, dtype=bool)  # true positions of this step (risk cost)
    trace_rows: list[dict] = []
    traced = np.array([e < trace_episodes for _, e in jobs])
    max_t = int(env_cfg.max_episode_steps)
    t_policy = t_env = t_kappa = 0.0
    bar = tqdm(total=max_t, desc="evaluate", unit="step", disable=not progress, leave=False)
    for t in range(max_t):
        if not alive.any():
            break
        t0 = time.perf_counter()
        was_alive = alive.copy()
        act = runner.act(obs)
        dis = np.zeros(n, dtype=bool)
        if dis_ctrl is not None:

            def score(cand, obs=obs):
                out = np.zeros(n)
                for idx, est_c, _, _ in groups:
                    out[idx] = est_c.candidate_info_gain(obs[idx], cand[idx])
                return out

            act, dis = dis_ctrl.choose(act, regime_prev, score)
            dis &= was_alive
        if last_act is not None:
            rough_sum[was_alive] += np.mean((act - last_act) ** 2, -1)[was_alive]
        last_act = np.array(act, dtype=float)
        if runner.state:
            h = torch.cat([v.reshape(n, -1) for v in runner.state.values()], -1).numpy()
        t1 = time.perf_counter()
        next_obs, reward, vx, cost = obs.copy(), np.zeros(n), np.zeros(n), np.zeros(n)
        stepping = np.flatnonzero(alive)
        for i in stepping:
            o, r, term, trunc, info = envs[i].step(act[i])
            priv = info["privileged"]
            next_obs[i], reward[i], vx[i] = o, r, priv["vx"]
            if qpos is None:
                qpos = np.zeros((n, len(priv["qpos"])))
            qpos[i], terminated[i] = priv["qpos"], term
            if runner.state:
                probe_h.append(h[i])
                probe_theta.append(priv["theta"])
                probe_rows.append((i, t))
            ret[i] += r
            length[i] += 1
            if term or trunc:
                alive[i] = False
                fell[i] = bool(term)
        cost[stepping] = step_cost(
            qpos[stepping], terminated[stepping], risk
        )  # one call for all envs
        t2 = time.perf_counter()
        s_theta, s_s, kap = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
        info_gain, z_theta = np.full(n, np.nan), np.full(n, np.nan)
        for idx, est_c, masked, delays in groups:
            # stressor in force at step t (sigma_s); masked dims leave MSE once o_{t+1} is masked;
            # envs that already ended feed no transition (the dual ensemble must not learn Δo = 0)
            out = est_c.step(
                obs[idx],
                act[idx],
                next_obs[idx],
                (t >= onset) & was_alive[idx],
                masked_dims=masked,
                delay_steps=delays,
                mask_active=(t + 1 >= onset) & was_alive[idx],
            )
            s_theta[idx], s_s[idx], kap[idx] = out["sigma_theta"], out["sigma_s"], out["kappa"]
            z_theta[idx] = out["z_theta"]
            if (
                "info_gain" in out
            ):  # estimators with gives_info_gain: online disagreement (Sec. 5.1)
                info_gain[idx] = out["info_gain"]
        t3 = time.perf_counter()
        stepped = was_alive  # envs that made step t
        kap0 = np.nan_to_num(kap)
        regime = select_regime(kap0, tau_low, tau_high)
        regime_prev = np.where(stepped, regime, regime_prev)
        post = stepped & (t >= onset)
        alpha_t, delta_t = schedules(kap0, tau_low, tau_high, rcfg, alpha_auto)
        cost_sum[stepped] += cost[stepped]
        viol[post] += cost[post] > delta_t[post]
        dis_cnt[stepped] += dis[stepped]
        new_high = post & (regime == 2) & (entered_high < 0)
        entered_high[new_high] = t
        watch = post & (entered_high >= 0) & (recovered < 0)
        calm[watch] = np.where(regime[watch] == 2, 0, calm[watch] + 1)
        done_rec = watch & (calm >= RECOVERY_STEPS)
        recovered[done_rec] = t - RECOVERY_STEPS + 1
        k_sum[post] += kap[post]
        st_sum[post] += s_theta[post]
        ss_sum[post] += s_s[post]
        k_cnt[post] += 1
        vx_sum[stepped] += vx[stepped]
        reg_cnt[post, regime[post]] += 1
        for i in np.flatnonzero(stepped & traced):
            c, e = jobs[i]
            trace_rows.append(
                {
                    "condition": c,
                    "episode": e,
                    "t": t,
                    "vx": vx[i],
                    "reward": reward[i],
                    "sigma_theta": s_theta[i],
                    "sigma_s": s_s[i],
                    "kappa": kap[i],
                    "regime": REGIME_NAMES[regime[i]] if groups else "",
                    "onset_active": t >= onset,
                    "info_gain": info_gain[i],
                    "z_theta": z_theta[i],
                    "cost": cost[i],
                    "alpha": alpha_t[i],
                    "delta": delta_t[i],
                    "lambda": lam,
                    "dis": bool(dis[i]),
                }
            )
        obs = next_obs
        t_policy, t_env, t_kappa = t_policy + t1 - t0, t_env + t2 - t1, t_kappa + t3 - t2
        bar.update(1)
    bar.close()
    gap_rows = np.full((n, 3), np.nan)
    probe = {}
    if probe_rows:
        rows_arr = np.array(probe_rows)
        y, _ = theta_matrix(probe_theta, rows_arr[:, 1] < onset)
        ep_of = np.array([jobs[i][1] for i in rows_arr[:, 0]])
        gap = probe_gap(np.stack(probe_h), y, ep_of)
        since = rows_arr[:, 1] - onset
        probe = window_gaps(gap, since)
        for i in range(n):
            m = rows_arr[:, 0] == i
            for j, g in enumerate(window_gaps(gap[m], since[m]).values()):
                gap_rows[i, j] = g
    with np.errstate(invalid="ignore", divide="ignore"):
        rows = [
            {
                "condition": c,
                "episode": e,
                "episode_seed": episode_seed(cfg.seed, e),
                "return": ret[i],
                "length": int(length[i]),
                "fell": bool(fell[i]),
                "kappa_mean_post_onset": k_sum[i] / k_cnt[i] if k_cnt[i] else np.nan,
                "sigma_theta_mean_post_onset": st_sum[i] / k_cnt[i] if k_cnt[i] else np.nan,
                "sigma_s_post_onset": ss_sum[i] / k_cnt[i] if k_cnt[i] else np.nan,
                "vx_mean": vx_sum[i] / max(length[i], 1),
                "action_roughness": rough_sum[i] / (length[i] - 1) if length[i] > 1 else np.nan,
                "cost_sum": cost_sum[i],
                "cost_per_1000": 1000 * cost_sum[i] / max(length[i], 1),
                "violations": int(viol[i]),
                "violation_rate": viol[i] / k_cnt[i] if k_cnt[i] else np.nan,
                "dis_frac": dis_cnt[i] / max(length[i], 1),
                "entered_high": bool(entered_high[i] >= 0),
                "kappa_recovery_steps": recovered[i] - onset if recovered[i] >= 0 else np.nan,
                **{f"epistemic_gap_{w}": gap_rows[i, j] for j, w in enumerate(_gap_windows())},
                **{
                    f"frac_{name}": reg_cnt[i, j] / k_cnt[i] if k_cnt[i] else np.nan
                    for j, name in enumerate(REGIME_NAMES)
                },
            }
            for i, (c, e) in enumerate(jobs)
        ]
    steps = int(length.sum())
    timing = {
        "env_steps": steps,
        "policy_s": t_policy,
        "env_s": t_env,
        "kappa_s": t_kappa,
        "steps_per_s": steps / max(t_policy + t_env + t_kappa, 1e-9),
        "kappa_overhead_frac": t_kappa / max(t_policy + t_env, 1e-9),
        "epistemic_gap": probe,
    }
    return pd.DataFrame(rows), pd.DataFrame(trace_rows, columns=TRACE_COLUMNS), timing


def _gap_windows():
    from epistrap.analysis.probe import WINDOWS, window_name

    return [window_name(lo, hi) for lo, hi in WINDOWS]


def evaluate(cfg: DictConfig, run_dir: Path) -> dict:
    """Run and write one configuration (episodes.csv, trace.csv, summary.json); the summary."""
    return evaluate_frames(cfg, run_dir)[0]


def evaluate_frames(cfg: DictConfig, run_dir: Path) -> tuple[dict, pd.DataFrame, pd.DataFrame]:
    """:func:`evaluate`, also handing back the episodes and trace frames it wrote."""
    t_start = time.perf_counter()
    torch.set_num_threads(1)  # tiny batched nets: threads only add overhead (and fight sweep jobs)
    run_dir = Path(run_dir)
    validate_stressor(cfg.stressor, cfg.env)
    validate_kappa_config(cfg.kappa)  # before any rollout: a bad value fails in one line, early
    validate_regime_config(cfg.regime)
    tau_low, tau_high = resolve_thresholds(cfg.regime, cfg.env)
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
    torch.manual_seed(int(cfg.seed))  # deterministic=false samples actions: reproducible per seed
    if int(cfg.episodes) < 1:
        raise EpistrapError(f"episodes={cfg.episodes}: must be >= 1")
    ckpt_path, agent_id = resolve_checkpoint(cfg.checkpoint)
    label = cfg.get("agent_label")
    if label is not None:
        if not str(label).strip() or any(ch in str(label) for ch in ",/ "):
            raise EpistrapError(
                f"agent_label={label!r}: expected a non-empty name without commas, slashes or spaces"
            )
        agent_id = str(label)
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
    trained = ckpt.get("maxinfo", {})
    lam = float(trained.get("pid", {}).get("value", float("nan")))
    alpha_auto = float(np.exp(trained["log_alpha"])) if "log_alpha" in trained else float("nan")
    eps, trace, timing = run_conditions(
        cfg,
        actor,
        list(cfg.conditions),
        int(cfg.episodes),
        estimator,
        int(cfg.trace_episodes),
        tau_low,
        tau_high,
        bool(cfg.progress),
        lam,
        alpha_auto,
    )
    epistemic_gap = timing.pop("epistemic_gap")
    timing.update(kappa_pretrain_s=t_pre, kappa_cache=cache_status)
    st = cfg.stressor
    obs_name, dyn_name = half_names(st, cfg.env)
    meta = {
        "configuration_id": configuration_id(cfg),
        "agent": agent_id,
        "env": cfg.env.name,
        "observation_stressor": obs_name,
        "dynamics_stressor": dyn_name,
        "seed": int(cfg.seed),
    }
    eps = pd.concat([pd.DataFrame([meta] * len(eps)), eps], axis=1)
    atomic_write_csv(eps, run_dir / "episodes.csv")
    trace.insert(0, "agent", agent_id)
    atomic_write_csv(trace, run_dir / "trace.csv")
    per_cond = eps.groupby("condition").agg(
        R=("return", "mean"),
        kappa=("kappa_mean_post_onset", "mean"),
        sigma_s=("sigma_s_post_onset", "mean"),
        fell=("fell", "mean"),
    )
    summary: dict[str, Any] = {
        "status": "ok",
        **meta,
        "onset": int(st.onset) if st is not None else 0,
        "tau_low": tau_low,
        "tau_high": tau_high,
        "checkpoint": str(ckpt_path),
        "checkpoint_frames": int(ckpt["frames"]),
        "episodes": int(cfg.episodes),
        "kappa": cfg.kappa.name,
        "mse_dims": cfg.kappa.mse_dims,
        **(estimator.summary() if estimator is not None else {"mu0": None, "sigma0": None}),
        "R": {c: float(v) for c, v in per_cond.R.items()},
        "kappa_mean_post_onset": {c: float(v) for c, v in per_cond.kappa.items()},
        "sigma_s_post_onset": {c: float(v) for c, v in per_cond.sigma_s.items()},
        "fell_frac": {c: float(v) for c, v in per_cond.fell.items()},
        "kappa_validity": _validity(
            trace,
            meta["configuration_id"],
            int(st.onset) if st is not None else 0,
            tau_low,
            tau_high,
        )
        if estimator is not None
        else None,
        "regime": cfg.regime.name,
        "lambda": lam,
        "cost_per_1000": {
            c: float(v) for c, v in eps.groupby("condition")["cost_per_1000"].mean().items()
        },
        "epistemic_gap": epistemic_gap,
        "timing": timing,
        "wall_s": time.perf_counter() - t_start,
    }
    atomic_write_text(run_dir / "summary.json", json.dumps(summary, indent=2, default=float))
    return summary, eps, trace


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
    rows = [
        f"  {c}: return {summary['R'][c]:8.1f}   kappa(post-onset) {summary['kappa_mean_post_onset'].get(c, float('nan')):.3f}"
        f"   sigma_s {summary['sigma_s_post_onset'].get(c, float('nan')):.4f}   fell {summary['fell_frac'][c]:.0%}"
        for c in summary["R"]
    ]
    print(
        f"epistrap evaluate: {summary['configuration_id']}  ({summary['episodes']} paired episodes/condition)"
    )
    print("\n".join(rows))
    print(f"  -> {run_dir}/episodes.csv, trace.csv, summary.json")
