"""Every YAML option of every config group composes against its dataclass schema."""

from __future__ import annotations

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf
from omegaconf.errors import ValidationError

from epistrap.config import register_configs
from epistrap.paths import conf_dir

register_configs()
GROUPS = ["env", "stressor", "randomize", "kappa", "regime", "agent", "experiment"]
TRAIN_PRESETS = (
    "learning_curve",
    "robust_single",
    "robust_joint",
    "robust_single_v1",
    "robust_joint_v1",
    "adaptive",
)


def options(group):
    return sorted(p.stem for p in (conf_dir() / group).glob("*.yaml"))


def _compose(name, overrides):
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        return compose(config_name=name, overrides=overrides)


@pytest.mark.parametrize("group,option", [(g, o) for g in GROUPS for o in options(g)])
@pytest.mark.parametrize("primary", ["train", "evaluate"])
def test_every_option_composes(primary, group, option):
    if primary == "evaluate" and (group in ("agent", "randomize") or option in TRAIN_PRESETS):
        pytest.skip(
            "evaluate takes the agent from the checkpoint; randomize and these presets are train's"
        )
    prefix = "+" if group in ("stressor", "randomize") else ""
    cfg = _compose(primary, [f"{prefix}{group}={option}"])
    OmegaConf.to_container(cfg, resolve=True)
    if group in ("env", "stressor", "kappa", "agent", "randomize"):
        assert cfg[group].name == option


def test_no_stressor_means_c1_and_combined_is_paper_c4():
    assert _compose("train", []).stressor is None
    c = _compose("train", ["+stressor=combined"]).stressor
    assert c.onset == 50 and c.condition == "C4"
    assert [p.kind for p in c.observation] == ["mask"] and c.observation[0].n == 1
    assert [(p.kind, p.steps) for p in c.dynamics] == [("action_delay", 1)]


def test_command_line_mixes_stressor_halves():
    c = _compose(
        "train", ["+stressor=combined", "stressor.onset=100", "stressor.dynamics.0.steps=2"]
    ).stressor
    assert c.onset == 100 and c.dynamics[0].steps == 2
    c = _compose(
        "train",
        [
            "+stressor=combined",
            "stressor.dynamics=[{kind: action_delay, steps: 1}, {kind: mass, scale: 2.0}]",
        ],
    ).stressor
    assert [p.kind for p in c.dynamics] == ["action_delay", "mass"] and c.dynamics[1].scale == 2.0


@pytest.mark.parametrize(
    "overrides",
    [
        ["agent.num_envs=many"],
        ["agent.typo_field=1"],
        ["+stressor=combined", "stressor.onset=soon"],
        ["kappa.members=x"],
    ],
)
def test_typos_and_wrong_types_fail_at_compose_time(overrides):
    with pytest.raises((ConfigCompositionException, ValidationError)):
        _compose("train", overrides)


def test_learning_curve_preset():
    cfg = _compose("train", ["experiment=learning_curve"])
    assert (
        cfg.agent.total_frames == 1_000_000
        and cfg.agent.collector == "async"
        and cfg.env.gym_id == "Walker2d-v5"
    )
