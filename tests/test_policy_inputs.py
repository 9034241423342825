"""What a policy reads after the observation (epistrap/policy/inputs.py, issue #39): a new input
is one class plus a config value, the checkpoint records the inputs so loading builds nothing to
learn their widths, and the agent config's input fields are read in that one module."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from epistrap.compose import compose_config
from epistrap.policy.inputs import INPUTS, PolicyInput, register_input
from epistrap.policy.load import load_policy
from epistrap.train import train
from epistrap.utils import EpistrapError

warnings.filterwarnings("ignore")
TINY = ["agent.num_envs=2", "agent.rollout_len=32", "agent.seq_len=16", "agent.num_minibatches=2",
        "agent.epochs=1", "agent.total_frames=64", "agent.checkpoint_interval=64",
        "agent.collector=sync", "progress=false"]  # fmt: skip


class EpisodeClock(PolicyInput):
    """The new input of the test: the step count of the episode / 100 (one column)."""

    width = 1

    def __init__(self, ctx, n):
        super().__init__(ctx, n)
        self.t = np.zeros(self.n)

    def reset(self, mask=None):
        self.t[slice(None) if mask is None else mask] = 0.0

    def features(self, obs, prev_action, privileged, first):
        out = self.t[:, None] / 100.0
        self.t += 1.0
        return out


@pytest.fixture
def clock():
    register_input("episode_clock")(EpisodeClock)
    yield "episode_clock"
    INPUTS.pop("episode_clock")


def test_a_new_input_is_one_class_and_a_config_value(tmp_path, clock):
    cfg = compose_config("train", [*TINY, "agent.prev_action=true", f"agent.inputs=[{clock}]"])
    train(cfg, tmp_path / "run")
    policy = load_policy(tmp_path / "run" / "checkpoint.pt", 17, "Walker2d-v5")
    assert policy.ckpt["obs_dim"] == 17 + 6 + 1
    assert policy.ckpt["policy_inputs"]["names"] == ["prev_action", clock]
    assert policy.ckpt["policy_inputs"]["widths"] == [6, 1]
    runner = policy.runner(2)
    obs = np.zeros((2, 17), np.float32)
    seen = [runner.inputs.observe(obs)[:, -1].copy() for _ in range(3)]
    np.testing.assert_allclose(seen, [[0, 0], [0.01, 0.01], [0.02, 0.02]])
    runner.reset(np.array([1]))  # env 1 starts a new episode: its clock restarts
    np.testing.assert_allclose(runner.inputs.observe(obs)[:, -1], [0.03, 0.0])
    from epistrap.evaluate import evaluate

    ev = compose_config("evaluate", [f"checkpoint={tmp_path / 'run' / 'checkpoint.pt'}",
                                     "+stressor=combined", "episodes=1", "kappa=none",
                                     "env.max_episode_steps=30", "trace_episodes=0",
                                     "progress=false"])  # fmt: skip
    assert set(evaluate(ev, tmp_path / "eval")["R"]) == {"C1", "C2", "C3", "C4"}


def test_an_unknown_input_is_a_one_line_error_naming_it(tmp_path):
    cfg = compose_config("train", [*TINY, "agent.inputs=[nope]"])
    with pytest.raises(EpistrapError, match="unknown input 'nope'") as err:
        train(cfg, tmp_path / "run")
    assert "prev_action" in str(err.value) and "\n" not in str(err.value)
    assert not (tmp_path / "run" / "checkpoint.pt").exists()


def test_a_recorded_checkpoint_loads_without_building_its_belief(tmp_path, monkeypatch):
    import torch

    from epistrap.belief import conditioning

    src = torch.load("epistrap/assets/walker2d_belief_finetune/checkpoint.pt", weights_only=False)
    assert "policy_inputs" not in src  # shipped before #39: derived from its config
    loads = []
    real = conditioning.load
    monkeypatch.setattr(conditioning, "load", lambda *a, **k: loads.append(a) or real(*a, **k))
    legacy = load_policy("epistrap/assets/walker2d_belief_finetune/checkpoint.pt", 17)
    assert len(loads) == 1 and legacy.inputs.names == ("prev_action", "belief")
    width = legacy.input_width
    src["policy_inputs"] = {"names": ["prev_action", "belief"], "widths": [6, width - 6],
                            "belief": "walker2d", "env_obs_dim": 17}  # fmt: skip
    torch.save(src, tmp_path / "recorded.pt")
    loads.clear()
    recorded = load_policy(tmp_path / "recorded.pt", 17)
    assert loads == [] and recorded.input_width == width
    with pytest.raises(EpistrapError, match="obs dim 17"):
        load_policy(tmp_path / "recorded.pt", 11, "Hopper-v5")
    src["policy_inputs"]["widths"] = [6, width - 5]  # a belief of another width than trained
    torch.save(src, tmp_path / "wrong.pt")
    with pytest.raises(EpistrapError, match="widths"):
        load_policy(tmp_path / "wrong.pt", 17).runner(1)


def _code_of(path: Path) -> str:
    """The source without its comments and string literals (docstrings, messages), as tokens;
    a string subscript or ``get`` argument stays, as ``<str:...>``."""
    import io
    import tokenize

    out = []
    for tok in tokenize.generate_tokens(io.StringIO(path.read_text()).readline):
        if tok.type == tokenize.COMMENT:
            continue
        if tok.type == tokenize.STRING:
            inner = tok.string.strip("rbuRBUfF").strip("\"'")
            out.append(f"<str:{inner}>" if inner.isidentifier() else "<str>")
        elif tok.type not in (tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT):
            out.append(tok.string)
    return " ".join(out)


FIELDS = "belief_input|belief_teacher|prev_action|inputs"
#: a field read off an agent config: ``a.belief_input``, ``agent_cfg.get("prev_action")``,
#: ``cfg.agent["inputs"]``, ``self.a.belief_teacher``
READ = re.compile(
    rf"(\b(?:a|agent|agent_cfg|cfg \. agent|self \. a) \. (?:{FIELDS})\b"
    rf"|get \( <str:(?:{FIELDS})>|\[ <str:(?:{FIELDS})> \])"
)


def test_the_input_fields_are_read_in_one_module():
    """``agent.prev_action``, ``belief_input``, ``belief_teacher``, ``inputs``: read in code only
    by epistrap/policy/inputs.py (their schema is epistrap/config/agent.py)."""
    root = Path(__file__).resolve().parents[1] / "epistrap"
    readers = {p.relative_to(root).as_posix() for p in root.rglob("*.py")
               if READ.search(_code_of(p))} - {"config/agent.py"}  # fmt: skip
    assert readers == {"policy/inputs.py"}, readers


def test_the_field_scan_sees_a_read_and_skips_prose(tmp_path):
    (tmp_path / "a.py").write_text(
        '"""agent.belief_input=walker2d"""\nx = cfg.get("belief_input")\n'
    )
    (tmp_path / "b.py").write_text('# a.belief_teacher\nraise E("agent.prev_action=true")\n')
    (tmp_path / "c.py").write_text("y = a.prev_action\n")
    found = [bool(READ.search(_code_of(tmp_path / f))) for f in ("a.py", "b.py", "c.py")]
    assert found == [True, False, True]
