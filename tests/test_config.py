"""Every YAML option of every config group composes against its dataclass schema; each default
is written once (the schema, or the YAML that differs from it), and options that inherit compose
to their parent except the keys they set."""

from __future__ import annotations

import pytest
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf
from omegaconf.errors import ValidationError

from epistrap import config as C
from epistrap.compose import compose_config as _compose
from epistrap.paths import conf_dir

GROUPS = ["env", "stressor", "randomize", "kappa", "regime", "agent", "experiment"]
TRAIN_PRESETS = (
    "walker2d_base",
    "rma_student",
    "widen_robust_single",
    "raw_features",
    "learning_curve",
    "robust_single",
    "robust_joint",
    "robust_single_v1",
    "robust_joint_v1",
    "adaptive",
    "belief_agent",
    "belief_finetune",
    "belief_rma_teacher",
    "belief_rma",
    "belief_rma_joint",
    "robust_single_joint",
    "belief_rma_teacher_scratch",
    "belief_rma_scratch",
    "belief_rma_teacher_raw",
    "belief_rma_teacher_zero",
    "belief_rma_raw",
    "distil_gear",
)


def options(group):
    return sorted(p.stem for p in (conf_dir() / group).glob("*.yaml"))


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


def test_command_line_wins_over_a_preset_and_a_preset_over_the_primary_config():
    assert _compose("train", []).seed == 0
    assert _compose("train", ["experiment=learning_curve"]).seed == 1
    assert _compose("train", ["experiment=learning_curve", "seed=5"]).seed == 5
    assert _compose("calibrate", []).seed == 1024 and _compose("evaluate", []).seed == 0


# ------------------------------------------------------------- one default, one place


def _leaves(node, prefix=""):
    """{dotted key: plain value} of a (Dict)Config or dict, lists as leaves."""
    node = OmegaConf.to_container(node, resolve=False) if OmegaConf.is_config(node) else node
    out = {}
    for k, v in node.items():
        if isinstance(v, dict):
            out.update(_leaves(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _differing(a, b):
    la, lb = _leaves(a), _leaves(b)
    assert la.keys() == lb.keys()
    return {k for k in la if la[k] != lb[k]}


@pytest.mark.parametrize(
    "agent,differs",
    [
        ("gru_ppo", {"name", "memory"}),
        ("lru_ppo", {"name", "memory"}),
        ("maxinfo_ppo", {"name", "trainer"}),
        ("mlp_ppo", {"name", "recurrent", "num_envs", "rollout_len", "num_minibatches", "lr"}),
    ],
)
def test_agent_options_compose_to_lstm_ppo_except_the_keys_they_set(agent, differs):
    lstm = _compose("train", [])
    other = _compose("train", [f"agent={agent}"])
    assert _differing(lstm.agent, other.agent) == differs
    rest = [k for k in lstm if k != "agent"]
    assert (
        _differing(OmegaConf.masked_copy(lstm, rest), OmegaConf.masked_copy(other, rest)) == set()
    )


def test_lstm_ppo_is_the_agent_schema():
    assert _leaves(_compose("train", []).agent) == _leaves(OmegaConf.structured(C.AgentConfig))


def test_calibrate_is_evaluate_plus_its_rule():
    ev, cal = _compose("evaluate", ["+stressor=combined"]), _compose("calibrate", [])
    extra = {"q_low", "q_high", "grid"}
    assert set(cal) - set(ev) == extra
    OmegaConf.set_struct(cal, False)
    for k in extra:
        cal.pop(k)
    assert _differing(ev, cal) == {"episodes", "trace_episodes", "seed"}


SCHEMAS = {
    "agent": C.AgentConfig,
    "kappa": C.KappaConfig,
    "regime": C.RegimeConfig,
    "train": C.TrainConfig,
    "evaluate": C.EvaluateConfig,
    "calibrate": C.CalibrateConfig,
}


def _yaml_and_parent(path):
    """(the keys a YAML sets, the values it would otherwise get: its schema's or its parent
    option's)."""
    own = OmegaConf.load(path)
    defaults = list(own.pop("defaults", []))
    own.pop("hydra", None)
    group = path.parent.name if path.parent != conf_dir() else path.stem
    parents = [d for d in defaults if isinstance(d, str) and d not in ("_self_",)]
    if path.parent == conf_dir() or parents == ["schema"]:
        parent = OmegaConf.structured(SCHEMAS[group])
    else:  # another option of the group
        (name,) = parents
        parent = _compose("train", [f"{group}={name}"])[group]
    return own, parent


@pytest.mark.parametrize(
    "path",
    [conf_dir() / f"{p}.yaml" for p in ("train", "evaluate", "calibrate")]
    + [p for g in ("agent", "kappa", "regime") for p in sorted((conf_dir() / g).glob("*.yaml"))],
    ids=lambda p: f"{p.parent.name}/{p.stem}",
)
def test_a_yaml_sets_only_what_differs_from_its_schema_or_parent(path):
    """A default lives in one place: the schema (epistrap/config/ documents each field) or the
    YAML that changes it. ``name`` is an option's identity and may equal the schema's default.
    env/, stressor/, randomize/ options stay complete descriptions (envs/registry.py reads env and
    stressor YAMLs raw for the gym ids), so they are not held to this."""
    own, parent = _yaml_and_parent(path)
    mine, theirs = _leaves(own), _leaves(parent)
    assert set(mine) <= set(theirs), "a key the schema does not have"
    repeated = {k for k in mine if k != "name" and mine[k] == theirs[k]}
    assert not repeated, f"{path.name} repeats its schema's / parent's value of {sorted(repeated)}"


@pytest.mark.parametrize("name", ["train", "evaluate", "calibrate"])
def test_top_level_configs_put_self_before_the_experiment_preset(name):
    defaults = list(OmegaConf.load(conf_dir() / f"{name}.yaml").defaults)
    keys = [d if isinstance(d, str) else next(iter(d)) for d in defaults]
    assert keys.index("_self_") == keys.index("experiment") - 1 == len(keys) - 2


@pytest.mark.parametrize("name", ["train", "evaluate", "calibrate"])
@pytest.mark.parametrize("stressor", ["combined", "masked", "delay"])
def test_plus_stressor_adds_the_stressor_option_as_is(name, stressor):
    plus = "" if name == "calibrate" else "+"  # calibrate has a stressor (combined) by default
    cfg = _compose(name, [f"{plus}stressor={stressor}"])
    raw = OmegaConf.load(conf_dir() / "stressor" / f"{stressor}.yaml")
    raw.pop("defaults")
    want = OmegaConf.merge(OmegaConf.structured(C.StressorConfig), raw)
    assert _leaves(cfg.stressor) == _leaves(want)


def test_presets_inherit_and_compose_to_what_they_composed_to_before():
    """The presets list only their differences (#39): robust_single's recipe on
    walker2d_base, the belief designs on it, each composing to its full recipe."""
    rs = _compose("train", ["experiment=robust_single"])
    assert (rs.agent.num_envs, rs.agent.rollout_len, rs.agent.collector) == (16, 128, "async")
    assert rs.agent.prev_action and rs.agent.gamma == 0.995 and rs.randomize.name == "grid_single"
    zero = _compose("train", ["experiment=belief_rma_teacher_zero"])
    assert zero.agent.belief_teacher and zero.agent.zero_features and not zero.agent.norm_features
    assert zero.agent.fall_penalty == 200.0 and zero.experiment.name == "belief_rma_teacher_zero"
    joint = _compose("train", ["experiment=belief_rma_joint"])
    assert joint.randomize.name == "grid_joint" and joint.resume == "belief_rma"
    adaptive = _compose("train", ["experiment=adaptive"])
    assert adaptive.agent.trainer == "maxinfo_ppo" and adaptive.agent.num_envs == 32
    assert adaptive.agent.total_frames == 3_000_000 and adaptive.randomize.name == "single"
    v1 = _compose("train", ["experiment=robust_joint_v1"])  # robust_single_v1 with randomize=joint
    assert v1.randomize.name == "joint" and v1.agent.total_frames == 3_000_000
    for name, parent_resume in (("belief_finetune", "robust_single"),
                                ("belief_rma_teacher", "robust_single")):  # fmt: skip
        c = _compose("train", [f"experiment={name}"])  # the widen_robust_single mixin
        assert c.resume == parent_resume and c.agent.widen_inputs, name
    for name, frames in (("belief_rma", 5_900_000), ("belief_rma_raw", 5_000_000),
                         ("belief_rma_scratch", 5_000_000)):  # fmt: skip
        c = _compose("train", [f"experiment={name}"])  # on rma_student
        assert c.resume == "TEACHER_RUN/checkpoint.pt" and c.agent.total_frames == frames, name
        assert c.agent.belief_input == "walker2d" and c.experiment.name == name
        assert c.agent.norm_features == (name != "belief_rma_raw"), name
    nominal = _compose("train", ["experiment=learning_curve"])  # walker2d_base's own parent
    assert (nominal.agent.num_envs, nominal.seed, nominal.agent.total_frames) == (32, 1, 1_000_000)
