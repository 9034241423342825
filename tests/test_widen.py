"""agent.widen_inputs (epistrap/policy/widen.py): a narrower checkpoint resumes into a run whose
policy reads more inputs, and starts out acting as it did."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import torch

from epistrap.compose import compose_config
from epistrap.policy.runner import PolicyRunner
from epistrap.policy.widen import _widen_tensor
from epistrap.train import make_trainer, train
from epistrap.utils import EpistrapError

warnings.filterwarnings("ignore")
BASE = ["+randomize=grid_single", "agent.prev_action=true", "agent.num_envs=2",
        "agent.rollout_len=64", "progress=false", "agent.collector=sync"]  # fmt: skip


@pytest.fixture(scope="module")
def narrow(tmp_path_factory):
    run = tmp_path_factory.mktemp("narrow")
    train(compose_config("train", [*BASE, "agent.total_frames=256"]), run)
    return run / "checkpoint.pt"


def _wide(narrow, tmp_path, *extra):
    wide = ["agent.belief_input=walker2d", "agent.widen_inputs=true", "agent.total_frames=512"]
    cfg = compose_config("train", [*BASE, *wide, f"resume={narrow}", *extra])
    return make_trainer(cfg, tmp_path / "wide")


def test_pad_keeps_old_columns_and_fills_new_ones():
    w = torch.arange(6.0).reshape(2, 3)
    out = _widen_tensor("lstm.weight_ih_l0", w, torch.Size([2, 5]), 2)
    assert torch.equal(out[:, :3], w) and torch.equal(out[:, 3:], torch.zeros(2, 2))
    var = _widen_tensor("norm.var", torch.full((3,), 4.0), torch.Size([5]), 2)
    assert var.tolist() == [4.0, 4.0, 4.0, 1.0, 1.0]
    with pytest.raises(EpistrapError, match="only the input width"):
        _widen_tensor("x.weight", w, torch.Size([3, 5]), 2)


def test_widened_policy_acts_as_the_narrow_one_whatever_the_new_inputs(narrow, tmp_path):
    from epistrap.policy.load import load_policy

    old_actor = load_policy(narrow).actor  # both runners get their whole input, previous action too
    trainer = _wide(narrow, tmp_path)
    assert trainer.obs_dim > 23 and trainer.frames == 256  # resumed: frames go on
    rng = np.random.default_rng(0)
    old, new = PolicyRunner(old_actor, 4), PolicyRunner(trainer.agent.actor.eval(), 4)
    for _ in range(20):  # memories carry the step's inputs: compare a whole sequence
        x = rng.normal(size=(4, 23)).astype(np.float32)
        feats = rng.normal(scale=5.0, size=(4, trainer.obs_dim - 23)).astype(np.float32)
        np.testing.assert_allclose(new.act(np.concatenate([x, feats], 1)), old.act(x),
                                   rtol=1e-5, atol=1e-6)  # fmt: skip


def test_widened_run_trains_and_without_the_flag_the_width_is_a_one_line_error(narrow, tmp_path):
    trainer = _wide(narrow, tmp_path)
    trainer.train()
    ckpt = torch.load(tmp_path / "wide" / "checkpoint.pt", weights_only=False)
    assert ckpt["frames"] >= 512 and ckpt["obs_dim"] == trainer.obs_dim
    with pytest.raises(EpistrapError, match="obs dim"):
        _wide(narrow, tmp_path, "agent.widen_inputs=false")


def test_widening_a_wider_or_different_checkpoint_is_a_one_line_error(narrow, tmp_path):
    from epistrap.policy.widen import widen_checkpoint

    trainer = _wide(narrow, tmp_path)  # a wide run: its modules are the targets
    ckpt = torch.load(narrow, weights_only=False)
    args = (trainer.agent.actor, trainer.agent.critic, trainer.optim)
    with pytest.raises(EpistrapError, match="widening needs more inputs"):
        widen_checkpoint(ckpt, *args, ckpt["obs_dim"])
    first = next(iter(ckpt["actor"]))
    odd = {**ckpt, "actor": {k: v for k, v in ckpt["actor"].items() if k != first}}
    with pytest.raises(EpistrapError, match="differs in more than its input width"):
        widen_checkpoint(odd, *args, trainer.obs_dim)


def test_zero_features_starts_a_fresh_policy_blind_to_the_feature_columns(tmp_path):
    feats = ["agent.belief_input=walker2d", "agent.belief_teacher=true", "agent.total_frames=256"]
    with pytest.raises(EpistrapError, match="zero_features=true: needs agent.belief_input"):
        make_trainer(compose_config("train", [*BASE, "agent.zero_features=true"]), tmp_path / "b")
    for zero in (True, False):
        cfg = compose_config("train", [*BASE, *feats, f"agent.zero_features={zero}"])
        trainer = make_trainer(cfg, tmp_path / f"z{zero}")
        rng = np.random.default_rng(0)
        a, b = PolicyRunner(trainer.agent.actor.eval(), 2), PolicyRunner(trainer.agent.actor, 2)
        same = True
        for _ in range(5):  # the memories carry the inputs: a whole sequence
            obs = rng.normal(size=(2, trainer.obs_dim)).astype(np.float32)
            other = obs.copy()
            other[:, -32:] = rng.normal(scale=3.0, size=(2, 32))  # only the features differ
            same &= bool(np.allclose(a.act(obs), b.act(other), rtol=1e-5, atol=1e-6))
        assert same is zero, f"zero_features={zero}: the action ignores the features: {same}"
        weights = [p for n, p in trainer.agent.policy.named_parameters() if "weight_ih" in n]
        assert len(weights) == 2 and all(bool((w[:, -32:] == 0).all()) is zero for w in weights)
        assert all(bool((w[:, :-32] != 0).any()) for w in weights)  # the rest keeps its init


def test_zero_feature_inputs_touches_only_the_input_weights_feature_columns():
    from epistrap.policy.widen import zero_feature_inputs

    lstm = torch.nn.LSTM(5, 5)  # hidden == input width: weight_hh must still be left alone
    hh = lstm.weight_hh_l0.detach().clone()
    assert zero_feature_inputs([lstm, lstm], 5, 2) == 1  # a shared module counted once
    assert torch.equal(lstm.weight_ih_l0[:, 3:], torch.zeros(20, 2))
    assert bool((lstm.weight_ih_l0[:, :3] != 0).any()) and torch.equal(lstm.weight_hh_l0, hh)
    for width in (0, 6):
        with pytest.raises(EpistrapError, match="zero_features: no weight reads a 5-wide"):
            zero_feature_inputs([torch.nn.Linear(5, 3)], 5, width)
