"""epistrap.api: ``evaluate`` (a shipped name, an agent object, an agent_source string; Hydra
overrides as a list; files in out_dir or a removed temp dir) gives the CLI code's numbers;
``analyze`` gives the tables and figures ``epistrap analyze`` writes."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from analysis_fixtures import build_sweep

import epistrap
from epistrap import api
from epistrap.compose import compose_config
from epistrap.evaluate import evaluate_frames
from epistrap.utils import EpistrapError

TINY = [
    "stressor.onset=20",
    "env.max_episode_steps=40",
    "kappa.t_pre=30",
    "kappa.epochs=10",
    "conditions=[C1,C4]",
]


class Constant:
    """A protocol agent: the same small torque in every env."""

    agent_id = "const"

    def __init__(self, action_space=None, value: float = 0.1):
        self.value = value

    def reset(self, n_envs_or_mask):
        if np.ndim(n_envs_or_mask) == 0:
            self.n = int(n_envs_or_mask)

    def act(self, obs):
        return np.full((len(obs), 6), self.value)


def make_constant(action_space):
    return Constant(action_space, value=-0.1)


def test_evaluate_a_shipped_agent_gives_the_cli_codes_frames(tmp_path):
    res = api.evaluate("nominal", stressor="combined", episodes=1, overrides=TINY)
    assert isinstance(res, api.Result) and res.run_dir is None
    assert list(res.episodes.condition) == ["C1", "C4"] and set(res.episodes.agent) == {"nominal"}
    assert res.summary["agent"] == "nominal" and not res.trace.empty
    cfg = compose_config("evaluate", ["+stressor=combined", "episodes=1", "progress=false", *TINY])
    _, eps, trace = evaluate_frames(cfg, tmp_path)
    pd.testing.assert_frame_equal(res.episodes, eps)
    pd.testing.assert_frame_equal(res.trace, trace)
    assert epistrap.evaluate_agent is api.evaluate and epistrap.analyze_sweep is api.analyze


def test_evaluate_an_agent_object_into_out_dir(tmp_path):
    res = api.evaluate(Constant(), stressor="combined", episodes=2, overrides=TINY,
                       out_dir=tmp_path / "run")  # fmt: skip
    assert res.run_dir == tmp_path / "run"
    on_disk = pd.read_csv(tmp_path / "run" / "episodes.csv")
    assert set(on_disk.agent) == {"const"} and len(on_disk) == 4
    assert res.summary["kappa_mean_post_onset"].keys() == {"C1", "C4"}
    assert res.summary["timing"]["kappa_cache"] == "off"  # an object has no identity to key on
    named = api.evaluate(Constant(), stressor="combined", episodes=1, label="mine",
                         kappa="none", overrides=TINY)  # fmt: skip
    assert set(named.episodes.agent) == {"mine"} and named.summary["kappa"] == "none"


def test_evaluate_an_agent_source_string_and_overrides_win(tmp_path):
    res = api.evaluate(f"callable:{__name__}:make_constant", stressor="combined", episodes=1,
                       overrides=[*TINY, "episodes=2"])  # fmt: skip
    assert res.summary["agent"].startswith("callable-") and len(res.episodes) == 4
    assert res.summary["agent_source"] == f"callable:{__name__}:make_constant"


def test_bad_input_is_one_line():
    with pytest.raises(EpistrapError, match="a list of Hydra overrides"):
        api.evaluate("nominal", overrides="episodes=1")
    with pytest.raises(EpistrapError, match="not an agent"):
        api.evaluate(object(), stressor="combined", overrides=TINY)
    with pytest.raises(EpistrapError, match="stressor.onset: no key 'onset'"):
        api.evaluate(Constant(), overrides=TINY)  # no stressor: no stressor.onset either
    with pytest.raises(EpistrapError, match="unknown kappa"):
        api.evaluate(Constant(), kappa="nope", overrides=TINY)
    with pytest.raises(EpistrapError, match="an agent object and checkpoint=nominal"):
        api.evaluate(Constant(), stressor="combined", overrides=[*TINY, "checkpoint=nominal"])
    with pytest.raises(EpistrapError, match="not a shipped agent"):
        api.evaluate("no_such_agent", stressor="combined", overrides=TINY)


def test_analyze_returns_the_analysis_tables_and_figures(tmp_path):
    sweep = build_sweep(tmp_path / "sweep")
    an = api.analyze(sweep, n_boot=50)
    assert an.out_dir == sweep / "analysis"
    effects = an.tables["interaction_effects"]
    assert set(effects.configuration_id) == {"A0", "A1", "B0", "C0"}
    assert "synergy_heatmap" in an.figures and an.figures["synergy_heatmap"].is_file()
    assert an.summary_md.startswith("#")
    other = api.analyze(sweep, tmp_path / "elsewhere", n_boot=50)
    assert other.out_dir == tmp_path / "elsewhere" and (other.out_dir / "summary.md").is_file()
    with pytest.raises(EpistrapError, match="does not exist"):
        api.analyze(tmp_path / "nope")
