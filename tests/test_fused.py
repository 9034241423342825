"""agent.impl=fused computes what TorchRL's ClipPPOLoss and policy compute (values, gradients,
samples), for every memory, with episode starts inside the training sequences."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.modules import set_recurrent_mode

from epistrap.compose import compose_config
from epistrap.rl.fused import FusedPolicy, FusedPPOLoss, segments
from epistrap.rl.trainer import PPOTrainer
from epistrap.utils import EpistrapError

warnings.filterwarnings("ignore")
TINY = [
    "agent.num_envs=2",
    "agent.rollout_len=32",
    "agent.seq_len=16",
    "agent.num_minibatches=2",
    "agent.epochs=2",
    "agent.total_frames=128",
    "agent.checkpoint_interval=0",
    "progress=false",
    "agent.collector=sync",
]
AGENTS = ["agent=lstm_ppo", "agent=gru_ppo", "agent=lru_ppo", "agent=mlp_ppo"]


def cfg_of(*overrides):
    return compose_config("train", [*TINY, *overrides])


def batch_after_gae(tr: PPOTrainer):
    """One collected batch (TorchRL policy), trained-looking normaliser stats, GAE applied, and
    extra episode starts planted inside the training sequences."""
    col = tr.make_collector(tr.frames_per_batch)
    batch = next(iter(col))
    col.shutdown()
    batch = tr.process_batch(batch)
    tr.agent.obs_norm.update(batch["observation"])
    with torch.no_grad(), set_recurrent_mode(True):
        tr.adv_module(batch)
    batch["is_init"][0, 5] = True
    batch["is_init"][1, 20] = True
    batch["is_init"][1, 22] = True
    return batch


def test_segments_cut_each_row_at_its_episode_starts():
    is_init = torch.tensor([[0, 0, 1, 0, 1], [1, 0, 0, 0, 0]], dtype=torch.bool)
    row_item, row_start, row_of, pos = segments(is_init)
    assert row_item.tolist() == [0, 0, 0, 1] and row_start.tolist() == [0, 2, 4, 0]
    assert row_of.tolist() == [[0, 0, 1, 1, 2], [3, 3, 3, 3, 3]]
    assert pos.tolist() == [[0, 1, 0, 1, 0], [0, 1, 2, 3, 4]]


@pytest.mark.parametrize("agent", AGENTS)
@pytest.mark.parametrize("entropy", [0.0, 0.01])
def test_fused_loss_equals_clip_ppo_loss_values_and_gradients(tmp_path, agent, entropy):
    cfg = cfg_of(agent, f"agent.entropy_coeff={entropy}", "agent.impl=torchrl")
    tr = PPOTrainer(cfg, tmp_path)
    assert tr.fused_loss is None
    fused = FusedPPOLoss(tr.agent, cfg.agent.clip_epsilon, cfg.agent.critic_coeff, entropy)
    batch = batch_after_gae(tr)
    mb = batch.reshape(-1, 16) if cfg.agent.recurrent else batch.reshape(-1)
    if cfg.agent.recurrent:
        assert bool(mb["is_init"].squeeze(-1)[:, 1:].any()), (
            "the minibatch must hold mid-sequence starts"
        )
    params = tr.parameters()
    results = []
    for loss_fn in (tr.loss_module, fused):
        torch.manual_seed(7)  # the entropy estimate draws one sample
        with set_recurrent_mode(True):
            out = loss_fn(mb.clone())
        total = (
            out["loss_objective"] + out["loss_critic"] + out.get("loss_entropy", torch.zeros(()))
        )
        grads = torch.autograd.grad(total, params, allow_unused=True)
        keys = ["loss_objective", "loss_critic", "kl_approx", "clip_fraction", "explained_variance"]
        keys += ["loss_entropy"] if entropy else []
        results.append(({k: out[k].detach().float().mean() for k in keys}, grads))
    (ref, g_ref), (got, g_got) = results
    for k in ref:
        torch.testing.assert_close(got[k], ref[k], rtol=1e-5, atol=1e-6, msg=k)
    n_grads = 0
    for a, b in zip(g_ref, g_got, strict=False):
        if a is None:
            assert b is None
            continue
        torch.testing.assert_close(b, a, rtol=1e-4, atol=1e-6)
        n_grads += int(a.abs().sum() > 0)
    assert n_grads > 5  # actor and critic both get gradients


def test_fused_loss_differs_when_a_planted_start_is_ignored(tmp_path):
    """The recurrent pieces matter: dropping the planted starts changes the loss."""
    cfg = cfg_of("agent=lstm_ppo")
    tr = PPOTrainer(cfg, tmp_path)
    batch = batch_after_gae(tr)
    mb = batch.reshape(-1, 16)
    cut = tr.fused_loss(mb.clone())
    mb_no = mb.clone()
    mb_no["is_init"][:, 1:] = False
    assert not torch.allclose(tr.fused_loss(mb_no)["loss_critic"], cut["loss_critic"])


@pytest.mark.parametrize("agent", AGENTS)
def test_fused_policy_equals_torchrl_policy(tmp_path, agent):
    cfg = cfg_of(agent)
    tr = PPOTrainer(cfg, tmp_path)
    batch = batch_after_gae(tr)
    td = batch[:, 9].exclude("next")
    td["is_init"][0] = True  # one env starting an episode: its state must be ignored
    fused = FusedPolicy(tr.agent)
    outs = []
    for pol in (tr.agent.policy, fused):
        torch.manual_seed(11)
        with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
            outs.append(pol(td.clone()))
    for key in fused.out_keys:
        torch.testing.assert_close(outs[1][key], outs[0][key], msg=str(key))
    # an inequality: rounding can only add differences, never hide a resample
    assert not torch.equal(outs[1]["action"], td.get("action"))  # freshly sampled


def test_fused_and_torchrl_updates_end_at_the_same_weights(tmp_path):
    """One whole update (GAE, epochs of shuffled minibatches, Adam) on the same batch from the
    same weights: both implementations end at the same actor and critic."""
    trainers = [
        PPOTrainer(cfg_of(f"agent.impl={impl}", "seed=3"), tmp_path / impl)
        for impl in ("fused", "torchrl")
    ]
    trainers[1].load_state_dict(trainers[0].state_dict())
    col = trainers[0].make_collector(trainers[0].frames_per_batch)
    batch = trainers[0].process_batch(next(iter(col)))
    col.shutdown()
    before = {k: v.clone() for k, v in trainers[0].agent.actor.state_dict().items()}
    metrics = [tr.update(batch.clone()) for tr in trainers]
    for part in ("actor", "critic"):
        a, b = (getattr(tr.agent, part).state_dict() for tr in trainers)
        for k in a:
            torch.testing.assert_close(a[k], b[k], rtol=1e-4, atol=1e-5, msg=f"{part}.{k}")
    # an inequality: any update at all moves some weight
    assert any(
        not torch.equal(before[k], v) for k, v in trainers[0].agent.actor.state_dict().items()
    )
    assert metrics[0]["loss_critic"] == pytest.approx(metrics[1]["loss_critic"], rel=1e-4)


def test_unknown_impl_is_a_one_line_error(tmp_path):
    with pytest.raises(EpistrapError, match="agent.impl='fast'"):
        PPOTrainer(cfg_of("agent.impl=fast"), tmp_path)


def test_a_variant_overriding_make_loss_runs_its_own_loss(tmp_path):
    class Custom(PPOTrainer):
        def make_loss(self):
            return super().make_loss()

    assert Custom(cfg_of(), tmp_path / "c").fused_loss is None
    assert PPOTrainer(cfg_of(), Path(tmp_path / "b")).fused_loss is not None


def _loss_and_grads(tr: PPOTrainer, mb):
    out = tr.fused_loss(mb.clone())
    grads = torch.autograd.grad(out["loss_objective"], tr.parameters(), allow_unused=True)
    return out, [g for g in grads if g is not None]


def test_decoupled_objective_without_lag_is_the_plain_one(tmp_path):
    """π_prox = π_behaviour (the sync collector's data): the same loss and gradients."""
    tr = PPOTrainer(cfg_of(), tmp_path)
    mb = batch_after_gae(tr).reshape(-1, 16)
    plain, g_plain = _loss_and_grads(tr, mb)
    mb_prox = mb.clone()
    mb_prox["prox_log_prob"] = mb["action_log_prob"].clone()
    dec, g_dec = _loss_and_grads(tr, mb_prox)
    torch.testing.assert_close(dec["loss_objective"], plain["loss_objective"])
    for a, b in zip(g_plain, g_dec, strict=True):
        torch.testing.assert_close(b, a)


def test_decoupled_objective_clips_against_the_updates_start_not_the_stale_data(tmp_path):
    """Data collected by an older policy (behaviour log-probs off by ±0.5): the plain objective
    clips many samples from the first step, the decoupled one none (π = π_prox there), with each
    sample weighted by π_prox / π_behaviour truncated at BEHAVIOUR_WEIGHT_MAX."""
    from epistrap.rl.fused import BEHAVIOUR_WEIGHT_MAX

    tr = PPOTrainer(cfg_of(), tmp_path)
    mb = batch_after_gae(tr).reshape(-1, 16)
    current = tr.fused_loss.log_prob(mb)
    sign = torch.where(
        torch.rand(current.shape, generator=torch.Generator().manual_seed(0)) < 0.5, 1.0, -1.0
    )
    mb["action_log_prob"] = current + 0.5 * sign
    plain, _ = _loss_and_grads(tr, mb)
    mb["prox_log_prob"] = current
    dec, g_dec = _loss_and_grads(tr, mb)
    assert float(plain["clip_fraction"]) > 0.3
    assert float(dec["clip_fraction"]) == 0.0
    assert sum(float(g.abs().sum()) for g in g_dec) > 0
    adv = mb["advantage"]
    adv = (adv - adv.mean()) / adv.std(correction=0).clamp_min(1e-4)
    weight = (-0.5 * sign).exp().clamp(max=BEHAVIOUR_WEIGHT_MAX).unsqueeze(-1)
    torch.testing.assert_close(dec["loss_objective"], -(weight * adv).mean(), rtol=1e-4, atol=1e-5)


def test_kl_lag_is_zero_with_the_sync_collector_and_decoupled_trains(tmp_path):
    """The first minibatch of a sync update is scored by the policy that collected it: kl_lag ≈ 0
    and nothing clipped; lag_correction=decoupled runs the same loop with π_prox set."""
    for lag in ("none", "decoupled"):
        tr = PPOTrainer(
            cfg_of(f"agent.lag_correction={lag}", "agent.total_frames=256"), tmp_path / lag
        )
        tr.train()
        for row in tr.log_rows:
            assert abs(row["kl_lag"]) < 1e-5 and row["clip_fraction_lag"] == 0.0
            assert row["kl_approx"] != 0.0  # the later minibatches moved the policy


def test_bad_lag_correction_is_a_one_line_error(tmp_path):
    with pytest.raises(EpistrapError, match="agent.lag_correction='vtrace'"):
        PPOTrainer(cfg_of("agent.lag_correction=vtrace"), tmp_path)
    with pytest.raises(EpistrapError, match="needs agent.impl=fused"):
        PPOTrainer(cfg_of("agent.lag_correction=decoupled", "agent.impl=torchrl"), tmp_path)

    class Custom(PPOTrainer):
        def make_loss(self):
            return super().make_loss()

    with pytest.raises(EpistrapError, match="brings its own loss"):
        Custom(cfg_of("agent.lag_correction=decoupled"), tmp_path / "custom")
