"""File contracts shared by the writers (``train``, ``evaluate``) and the readers (``analysis``,
notebooks): condition names, the columns each CSV must carry, and the defaults a reader falls
back on. Pure Python, no torch: ``epistrap analyze`` imports it without the learner stack.

Writers may add columns; nobody renames or drops a column listed here
(``docs/architecture.md``, "File contracts").
"""

from __future__ import annotations

#: C1 nominal, C2 observation half only (PO), C3 dynamics half only (θ shift), C4 both
CONDITIONS = ("C1", "C2", "C3", "C4")

#: regime codes 0/1/2 of the selector (paper Table 1)
REGIME_NAMES = ("low", "transition", "high")

#: episodes.csv (one row per evaluated episode) — the columns a reader may rely on
EPISODE_COLUMNS = (
    "configuration_id",
    "env",
    "observation_stressor",
    "dynamics_stressor",
    "seed",
    "condition",
    "episode",
    "return",
    "length",
    "fell",
    "kappa_mean_post_onset",
)

#: ... and the full set ``evaluate`` writes, in order: the metadata, then each metric's
#: columns (``epistrap.evaluation.metrics.METRICS``; a new column = one metric class + its name
#: here; ``tests/test_driver.py`` checks the two agree)
EPISODE_META = ("configuration_id", "agent", "env", "observation_stressor", "dynamics_stressor",
                "seed", "suite")  # fmt: skip
EPISODE_METRICS = (
    "condition", "episode", "episode_seed",  # Identity
    "return", "length", "fell",  # Returns
    "kappa_mean_post_onset", "sigma_theta_mean_post_onset", "sigma_s_post_onset",  # KappaPostOnset
    "vx_mean",  # ForwardVelocity
    "action_roughness",  # ActionRoughness
    "cost_sum", "cost_per_1000", "violations", "violation_rate",  # RiskCost
    "dis_frac",  # DISFraction
    "entered_high", "kappa_recovery_steps",  # KappaRecovery
    "epistemic_gap_0_50", "epistemic_gap_50_200", "epistemic_gap_200_end",  # EpistemicGap
    "frac_low", "frac_transition", "frac_high",  # RegimeOccupancy
    "probe_info_gain_pre", "probe_info_gain_post", "probe_rank_pre", "probe_rank_post",  # Probe
)  # fmt: skip
EPISODE_WRITTEN = EPISODE_META + EPISODE_METRICS

#: trace.csv (every step of the traced episodes) — contract columns ...
TRACE_COLUMNS = (
    "condition",
    "episode",
    "t",
    "vx",
    "reward",
    "sigma_theta",
    "sigma_s",
    "kappa",
    "regime",
)
#: ... and the full set ``evaluate`` writes, in order
TRACE_WRITTEN = TRACE_COLUMNS + (
    "onset_active",
    "info_gain",
    "z_theta",
    "cost",
    "alpha",
    "delta",
    "lambda",
    "dis",
)

#: train_log.csv (one row per collector batch)
TRAIN_LOG_COLUMNS = (
    "frames",
    "iteration",
    "episode_return_mean",
    "episode_length_mean",
    "episodes",
    "loss_objective",
    "loss_critic",
    "kl_approx",
    "clip_fraction",
    "entropy",
    "explained_variance",
    "lr",
    "fps",
    "collect_s",
    "update_s",
    "wall_s",
)

#: paper: perturbations from t > 50; Walker2d thresholds τ_low 0.2, τ_high 0.5 (App. B).
#: EnvConfig takes its τ defaults from here; analysis uses them when a summary.json lacks them.
DEFAULT_ONSET = 50
DEFAULT_TAU_LOW = 0.2
DEFAULT_TAU_HIGH = 0.5
