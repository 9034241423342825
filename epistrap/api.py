"""The Python API: evaluate an agent, analyse a sweep — the CLI's own code, called from Python.

    import epistrap.api as ea
    res = ea.evaluate("nominal", stressor="combined", episodes=2)     # a Result
    res.episodes, res.trace, res.summary                              # DataFrames, dict
    res = ea.evaluate("sb3:ppo.zip", stressor="combined", overrides=["+dynamics=mass1_5"])
    res = ea.evaluate(my_agent, stressor="combined", out_dir="outputs/mine")  # files kept there
    an = ea.analyze("multirun/evaluate/tiny/DATE")                    # an Analysis
    an.tables["interaction_effects"], an.figures["synergy_heatmap"], an.summary_md

:func:`evaluate` composes the ``epistrap evaluate`` config (:func:`epistrap.compose.compose_config`,
Hydra overrides as a list) and runs :func:`epistrap.evaluate.evaluate_frames`; :func:`analyze`
runs :func:`epistrap.analysis.run_analyze` and reads its outputs back with
:func:`~epistrap.analysis.load_analysis` / :func:`~epistrap.analysis.figure_paths`. Also
exported as ``epistrap.evaluate_agent`` and ``epistrap.analyze_sweep``.

For scripts (the benchmarks are its users, issue #39) the module also names the library's
building blocks in one place, :data:`SCRIPTING`, each imported on first use (``import
epistrap`` stays free of torch and MuJoCo): composing and running a config
(``compose_config``, ``evaluate_config``, ``train_config``, ``make_trainer``), loading a policy
(``load_policy``, ``load_checkpoint``, ``resolve_checkpoint``), the analysis' readers and tables
(``collect_sweep``, ``md_table``, ``bootstrap_mean_ci``, ``auroc`` …), the belief's and κ's
pieces, checkpoint selection (``score_checkpoint`` …) and, for profiling, the trainer's parts.

    from epistrap.api import compose_config, evaluate_config
    evaluate_config(compose_config("evaluate", ["+stressor=combined"]), "outputs/run")
"""

from __future__ import annotations

import re
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from epistrap.utils import EpistrapError

_PLAIN = re.compile(r"^[\w./+@:-]+$")


@dataclass
class Result:
    """One evaluation: ``episodes.csv`` and ``trace.csv`` as frames, ``summary.json`` as a dict,
    and the run dir the files are in (None: they went to a temporary dir, since removed)."""

    episodes: pd.DataFrame
    trace: pd.DataFrame
    summary: dict
    run_dir: Path | None = None


@dataclass
class Analysis:
    """An ``epistrap analyze`` output dir: its CSV tables as frames (keys of
    :data:`epistrap.analysis.CSV_FILES`), its figures as paths (by file stem), summary.md."""

    out_dir: Path
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    figures: dict[str, Path] = field(default_factory=dict)

    @property
    def summary_md(self) -> str:
        path = self.out_dir / "summary.md"
        return path.read_text() if path.is_file() else ""


def _value(v) -> str:
    """A Hydra override value: as it is when plain, else quoted."""
    s = str(v)
    return s if _PLAIN.match(s) else "'" + s.replace("\\", "\\\\").replace("'", "\\'") + "'"


def agent_overrides(agent) -> tuple[list[str], object]:
    """(overrides, agent object or None): None -> the default agent; a ``KIND:SPEC`` string ->
    ``agent_source=``; another string or a path -> ``checkpoint=`` (a shipped name,
    ``NAME@SEED``, a ``.pt`` file, a run dir); anything else must be a protocol agent."""
    from epistrap.policy.adapters import SOURCES

    if agent is None:
        return [], None
    if isinstance(agent, (str, Path)):
        s = str(agent)
        key = "agent_source" if s.partition(":")[0] in SOURCES and ":" in s else "checkpoint"
        return [f"{key}={_value(s)}"], None
    return [], agent


def evaluate_overrides(agent, *, stressor, episodes, kappa, seed, label, progress, overrides):
    """The override list :func:`evaluate` composes (its own keywords first, ``overrides``
    last, so they win), and the agent object if one was given."""
    ovs, obj = agent_overrides(agent)
    if stressor is not None:
        ovs.append(f"+stressor={_value(stressor)}")
    for key, v in (("episodes", episodes), ("kappa", kappa), ("seed", seed),
                   ("agent_label", label)):  # fmt: skip
        if v is not None:
            ovs.append(f"{key}={_value(v)}")
    ovs.append(f"progress={str(bool(progress)).lower()}")
    if isinstance(overrides, str):
        raise EpistrapError(f"overrides={overrides!r}: expected a list of Hydra overrides")
    return [*ovs, *map(str, overrides)], obj


def compose_evaluate(overrides: list[str]):
    """The ``epistrap evaluate`` config of ``overrides``, with the command line's one-line
    checks first (unknown group options, unknown keys) and any other composition error in one
    line too."""
    from epistrap.compose import compose_config
    from epistrap.hydra_app import check_group_overrides, check_override_keys

    check_group_overrides(overrides)
    check_override_keys("evaluate", overrides)
    try:
        return compose_config("evaluate", overrides)
    except Exception as e:  # noqa: BLE001 - Hydra's and OmegaConf's errors, in one line
        first = (str(e).strip().splitlines() or [type(e).__name__])[0]
        raise EpistrapError(f"cannot compose the evaluate config: {first}") from None


def evaluate(
    agent=None,
    *,
    stressor: str | None = None,
    episodes: int | None = None,
    kappa: str | None = None,
    seed: int | None = None,
    label: str | None = None,
    overrides: Sequence[str] = (),
    out_dir: str | Path | None = None,
    progress: bool = False,
) -> Result:
    """``epistrap evaluate`` from Python. ``agent``: a protocol agent object
    (docs/protocol.md), a shipped name, ``NAME@SEED``, a checkpoint path or an ``agent_source``
    string (``sb3:MODEL.zip``, ``torchrl:MODULE.pt``, ``callable:MODULE:FUNCTION``); None: the
    default (nominal). ``stressor``: a ``conf/stressor`` option (``+stressor=``; None: none, as
    on the command line); ``episodes``, ``kappa`` (a ``conf/kappa`` option), ``seed``,
    ``label`` (``agent_label``): those keys; ``overrides``: any other Hydra overrides, applied
    last. The files go to ``out_dir`` when given, else to a temporary dir removed afterwards."""
    from epistrap.evaluate import evaluate_frames

    ovs, obj = evaluate_overrides(agent, stressor=stressor, episodes=episodes, kappa=kappa,
                                  seed=seed, label=label, progress=progress,
                                  overrides=overrides)  # fmt: skip
    cfg = compose_evaluate(ovs)
    if out_dir is not None:
        summary, eps, trace = evaluate_frames(cfg, Path(out_dir), agent=obj)
        return Result(eps, trace, summary, Path(out_dir))
    with tempfile.TemporaryDirectory(prefix="epistrap-eval-") as tmp:
        summary, eps, trace = evaluate_frames(cfg, Path(tmp), agent=obj)
    return Result(eps, trace, summary, None)


def analyze(
    sweep_dir: str | Path,
    out_dir: str | Path | None = None,
    *,
    n_boot: int = 2000,
    seed: int = 0,
    k: int = 5,
) -> Analysis:
    """``epistrap analyze SWEEP_DIR`` from Python: writes the analysis (default
    ``SWEEP_DIR/analysis``) and returns its tables and figure paths."""
    from epistrap.analysis import figure_paths, load_analysis, run_analyze

    out = Path(run_analyze(sweep_dir, out_dir, n_boot=n_boot, seed=seed, k=k))
    return Analysis(out, load_analysis(out), figure_paths(out))


#: the scripting surface: name -> (module, attribute), imported on first use
SCRIPTING: dict[str, tuple[str, str]] = {
    # configs and runs
    "compose_config": ("epistrap.compose", "compose_config"),
    "register_configs": ("epistrap.config", "register_configs"),
    "KappaConfig": ("epistrap.config", "KappaConfig"),
    "conf_dir": ("epistrap.paths", "conf_dir"),
    "evaluate_config": ("epistrap.evaluate", "evaluate"),
    "run_conditions": ("epistrap.evaluate", "run_conditions"),
    "pretrain_kappa": ("epistrap.evaluate", "pretrain_kappa"),
    "train_config": ("epistrap.train", "train"),
    "make_trainer": ("epistrap.train", "make_trainer"),
    "make_env": ("epistrap.envs", "make_env"),
    "EnvBatch": ("epistrap.evaluation.envbatch", "EnvBatch"),
    "ToyRobotEnv": ("epistrap.envs.toy_robot", "ToyRobotEnv"),
    "truth_nll": ("epistrap.envs.toy_belief", "truth_nll"),
    # policies and checkpoints
    "load_policy": ("epistrap.policy.load", "load_policy"),
    "load_checkpoint": ("epistrap.policy.checkpoint", "load_checkpoint"),
    "build_agent": ("epistrap.policy.networks", "build_agent"),
    "resolve_checkpoint": ("epistrap.paths", "resolve_checkpoint"),
    "reference_checkpoint": ("epistrap.paths", "reference_checkpoint"),
    "score_checkpoint": ("epistrap.ship", "score_checkpoint"),
    "score_candidates": ("epistrap.ship", "score_candidates"),
    "find_candidates": ("epistrap.ship", "find_candidates"),
    "choose": ("epistrap.ship", "choose"),
    "write_average": ("epistrap.ship", "write_average"),
    # training internals, for profiling
    "PPOTrainer": ("epistrap.rl.trainer", "PPOTrainer"),
    "FusedPolicy": ("epistrap.rl.fused", "FusedPolicy"),
    "LeanRollout": ("epistrap.rl.lean_collector", "LeanRollout"),
    # κ and the belief
    "KappaEstimator": ("epistrap.kappa", "KappaEstimator"),
    "entropies": ("epistrap.kappa", "entropies"),
    "Belief": ("epistrap.belief", "Belief"),
    "credible_coverage": ("epistrap.belief", "credible_coverage"),
    "theta_mean": ("epistrap.belief", "theta_mean"),
    "time_to_identify": ("epistrap.belief", "time_to_identify"),
    "kind_index": ("epistrap.belief.targets", "kind_index"),
    "observation_targets": ("epistrap.belief.targets", "observation_targets"),
    "theta_vector": ("epistrap.belief.targets", "theta_vector"),
    "TeacherFeatures": ("epistrap.belief.teacher", "TeacherFeatures"),
    "theta_predictive": ("epistrap.belief.predictive", ""),  # the module (fit, nll, save …)
    # reading results
    "collect_sweep": ("epistrap.analysis.collect", "collect_sweep"),
    "md_table": ("epistrap.analysis.report_format", "md_table"),
    "bootstrap_mean_ci": ("epistrap.analysis.stats", "bootstrap_mean_ci"),
    "auroc": ("epistrap.analysis.validity", "auroc"),
    "detection_delay": ("epistrap.analysis.validity", "detection_delay"),
    "probe_did": ("epistrap.analysis.leaderboard", "probe_did"),
    # files and errors
    "EpistrapError": ("epistrap.utils", "EpistrapError"),
    "atomic_write_csv": ("epistrap.utils", "atomic_write_csv"),
    "atomic_write_text": ("epistrap.utils", "atomic_write_text"),
    "read_run_csv": ("epistrap.utils", "read_run_csv"),
}


def __getattr__(name: str):
    """A :data:`SCRIPTING` name, imported on first use (PEP 562)."""
    if name not in SCRIPTING:
        raise AttributeError(f"module 'epistrap.api' has no attribute {name!r}")
    import importlib

    module, attr = SCRIPTING[name]
    value = importlib.import_module(module)
    value = getattr(value, attr) if attr else value
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(SCRIPTING))
