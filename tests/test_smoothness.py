"""agent.smooth_coeff: CAPS's temporal term (epistrap/rl/smoothness.py) and its wiring."""

from __future__ import annotations

import warnings

import pandas as pd
import pytest
import torch
from torchrl.modules import set_recurrent_mode

from epistrap.rl.smoothness import minibatch_loc, temporal_smoothness
from epistrap.rl.trainer import PPOTrainer
from epistrap.utils import EpistrapError
from tests.test_fused import batch_after_gae, cfg_of

warnings.filterwarnings("ignore")


def test_temporal_smoothness_by_hand_skips_pairs_that_cross_an_episode_start():
    a = torch.tensor(
        [[[0.0, 0.5], [0.2, 0.1], [-0.3, 0.4], [0.0, 0.0]]]
    )  # target actions, [1, 4, 2]
    loc = torch.atanh(a)
    is_init = torch.tensor([[[False], [False], [True], [False]]])
    # pairs (0,1) and (2,3); (1,2) crosses the start at step 2
    d01 = ((0.2 - 0.0) ** 2 + (0.1 - 0.5) ** 2) / 2
    d23 = ((0.0 + 0.3) ** 2 + (0.0 - 0.4) ** 2) / 2
    got = temporal_smoothness(loc, is_init)
    assert got.item() == pytest.approx((d01 + d23) / 2, rel=1e-5)
    all_pairs = temporal_smoothness(loc, torch.zeros_like(is_init))
    d12 = ((-0.3 - 0.2) ** 2 + (0.4 - 0.1) ** 2) / 2
    assert all_pairs.item() == pytest.approx((d01 + d12 + d23) / 3, rel=1e-5)


def test_temporal_smoothness_is_zero_for_a_constant_policy_and_with_no_pair_left():
    loc = torch.full((3, 5, 2), 0.7)
    assert temporal_smoothness(loc, torch.zeros(3, 5, 1, dtype=torch.bool)).item() == 0.0
    rough = torch.randn(2, 3, 2)
    assert temporal_smoothness(rough, torch.ones(2, 3, 1, dtype=torch.bool)).item() == 0.0


@pytest.mark.parametrize("memory", ["agent=lstm_ppo", "agent=gru_ppo"])
def test_the_fused_loss_keeps_the_loc_the_torchrl_actor_computes(tmp_path, memory):
    tr = PPOTrainer(cfg_of(memory, "agent.smooth_coeff=0.5"), tmp_path)
    assert tr.fused_loss is not None and tr.fused_loss.keep_loc
    mb = batch_after_gae(tr).reshape(-1, 16)
    assert bool(mb["is_init"].squeeze(-1)[:, 1:].any())
    with set_recurrent_mode(True):
        out = tr.fused_loss(mb.clone())
    via_actor = minibatch_loc(tr.agent, mb, {})  # no loc given: one pass of the TorchRL actor
    torch.testing.assert_close(out["loc"], via_actor, rtol=1e-5, atol=1e-6)
    assert out["loc"].requires_grad
    off = PPOTrainer(cfg_of(memory), tmp_path / "off")
    assert not off.fused_loss.keep_loc


@pytest.mark.parametrize("impl", ["fused", "torchrl"])
def test_training_with_the_term_logs_it_and_makes_the_policy_smoother(tmp_path, impl):
    """Same seed, same first batch: a λ_T that dominates the loss drives the step-to-step change
    of the mean action on that batch below what the plain update leaves."""
    rough = {}
    for coeff in (0.0, 1e4):
        cfg = cfg_of(f"agent.impl={impl}", f"agent.smooth_coeff={coeff}", "agent.epochs=8")
        tr = PPOTrainer(cfg, tmp_path / f"{impl}{coeff}")
        batch = batch_after_gae(tr)
        metrics = tr.update(batch.clone())
        assert ("loss_smooth" in metrics) == (coeff > 0)
        mb = batch.reshape(-1, 16)
        with torch.no_grad():
            rough[coeff] = float(
                temporal_smoothness(minibatch_loc(tr.agent, mb, {}), mb["is_init"])
            )
    assert rough[1e4] < 0.5 * rough[0.0]


def test_a_short_run_writes_the_term_into_train_log(tmp_path):
    cfg = cfg_of("agent.smooth_coeff=1.0", "agent.total_frames=128")
    PPOTrainer(cfg, tmp_path).train()
    log = pd.read_csv(tmp_path / "train_log.csv")
    assert "loss_smooth" in log and (log["loss_smooth"] > 0).all()


@pytest.mark.parametrize(
    "overrides, needle",
    [
        (["agent.smooth_coeff=-0.1"], "agent.smooth_coeff=-0.1: must be >= 0"),
        (["agent=mlp_ppo", "agent.smooth_coeff=1.0"], "needs a recurrent agent"),
    ],
)
def test_bad_smooth_coeff_is_a_one_line_error(tmp_path, overrides, needle):
    with pytest.raises(EpistrapError, match=needle.replace(".", r"\.")):
        PPOTrainer(cfg_of(*overrides), tmp_path)
