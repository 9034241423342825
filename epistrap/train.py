"""``epistrap train``: build the trainer that ``agent.trainer`` names, resume it if asked, run it.

The algorithm lives in :class:`epistrap.rl.trainer.PPOTrainer` (hooks for variants); this
module only checks the config for values ``train`` would otherwise accept and ignore.
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

import epistrap.rl.distil  # noqa: F401  (registers agent.trainer=ppo_distil)
import epistrap.rl.maxinfo  # noqa: F401  (registers agent.trainer=maxinfo_ppo)
import epistrap.rl.sac  # noqa: F401  (registers agent.trainer=sac)
from epistrap.config import RegimeConfig
from epistrap.envs import validate_stressor
from epistrap.policy.checkpoint import load_checkpoint
from epistrap.regime import validate_regime_config
from epistrap.rl.trainer import PPOTrainer, trainer_class
from epistrap.utils import EpistrapError


def check_train_config(cfg: DictConfig) -> None:
    """One-line errors for config that train accepts but does not use (yet)."""
    validate_regime_config(cfg.regime)
    if (
        cfg.agent.get("trainer") or "ppo"
    ) == "maxinfo_ppo":  # acts on κ, α(κ), δ(κ) while it learns
        from epistrap.rl.maxinfo import validate_maxinfo

        validate_maxinfo(cfg)
    elif cfg.regime.name != "passive":
        raise EpistrapError(
            f"regime.name={cfg.regime.name!r}: a plain PPO agent does not act on regimes while it "
            "learns; use regime=adaptive with evaluate, or train agent=maxinfo_ppo"
        )
    elif cfg.kappa is not None and cfg.kappa.name != "none":
        raise EpistrapError(
            f"kappa={cfg.kappa.name}: epistrap train runs no kappa estimator "
            "(kappa is measured by evaluate/calibrate); drop the override"
        )
    defaults = RegimeConfig()
    for key in ("tau_low", "tau_high", "alpha_max", "delta_max", "delta_min"):
        if (cfg.agent.get("trainer") or "ppo") != "maxinfo_ppo" and cfg.regime.get(key) != getattr(
            defaults, key
        ):
            raise EpistrapError(
                f"regime.{key}={cfg.regime.get(key)}: the passive regime of train acts on "
                "nothing; set regime thresholds for evaluate/calibrate instead"
            )
    validate_stressor(cfg.stressor, cfg.env)
    if cfg.get("randomize") is not None:
        if cfg.stressor is not None:
            raise EpistrapError(
                f"+stressor={cfg.stressor.name} with +randomize={cfg.randomize.name}: "
                "randomize draws each episode's stressor itself; give one of them"
            )
        from epistrap.envs.randomize import validate_randomize

        validate_randomize(cfg.randomize, cfg.env)


def resume_path(value) -> str | None:
    """``resume=`` value -> checkpoint path: a shipped agent's name or ``NAME@SEED``
    (``resume=nominal`` fine-tunes the shipped nominal agent from any directory; an unshipped
    seed is a one-line error listing the shipped ones), or a path as given."""
    from epistrap.paths import is_agent_ref, resolve_checkpoint

    if not value:
        return None
    if not is_agent_ref(value):
        return str(value)
    try:
        return str(resolve_checkpoint(value)[0])
    except EpistrapError as e:  # the same message, naming the key it came from
        raise EpistrapError(str(e).replace("checkpoint=", "resume=", 1)) from None


def make_trainer(cfg: DictConfig, run_dir: Path) -> PPOTrainer:
    check_train_config(cfg)
    source = resume_path(cfg.resume)
    resume = load_checkpoint(source) if source else None
    trainer = trainer_class(cfg.agent)(cfg, Path(run_dir))
    if resume is not None:
        trainer.load_state_dict(resume, source=source)
    return trainer


def train(cfg: DictConfig, run_dir: Path) -> dict:
    """Train (or resume) and write checkpoint.pt, train_log.csv, summary.json into ``run_dir``."""
    return make_trainer(cfg, run_dir).train()
