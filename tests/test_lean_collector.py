"""agent.collector=lean / lean_sync: the batch TorchRL's collector would have made (same keys,
dtypes and numbers), a worker that collects each batch with one weight version, and clear
errors where it does not apply."""

from __future__ import annotations

import copy
import warnings
from functools import partial

import pytest
import torch

from epistrap.compose import compose_config
from epistrap.rl.lean_collector import LeanCollector, LeanRollout, batch_buffer
from epistrap.rl.torchrl_env import vector_env_factory
from epistrap.rl.trainer import PPOTrainer, trainer_class
from epistrap.utils import EpistrapError

warnings.filterwarnings("ignore")
TINY = [
    "agent.num_envs=4",
    "agent.rollout_len=32",
    "agent.seq_len=16",
    "agent.num_minibatches=2",
    "agent.epochs=1",
    "agent.checkpoint_interval=0",
    "progress=false",
]


def trainer(tmp_path, collector, *overrides) -> PPOTrainer:
    import epistrap.rl.maxinfo  # noqa: F401  (registers maxinfo_ppo)

    cfg = compose_config("train", [*TINY, f"agent.collector={collector}", *overrides])
    return trainer_class(cfg.agent)(cfg, tmp_path / collector)


def batches(tr: PPOTrainer, n: int) -> list:
    col = tr.make_collector(n * tr.frames_per_batch)
    torch.manual_seed(7)  # TorchRL's collector draws from the RNG while it is built; ours not
    try:
        return [b.clone() for b in col]
    finally:
        col.shutdown()


@pytest.mark.parametrize(
    "overrides",
    [
        [],  # LSTM
        ["agent=gru_ppo", "agent.prev_action=true", "+randomize=grid_single"],
        ["agent=mlp_ppo"],
        ["+randomize=grid_single", "agent.prev_action=true", "agent.belief_input=walker2d"],
        ["+randomize=grid_single", "agent.belief_input=walker2d", "agent.belief_teacher=true"],
        ["agent=maxinfo_ppo", "+stressor=combined"],  # the trainer-only risk cost and nominal flag
    ],
    ids=[
        "lstm",
        "gru_prev_action_randomized",
        "mlp",
        "belief_features",
        "belief_teacher",
        "maxinfo_risk_cost",
    ],  # fmt: skip
)
def test_lean_sync_batch_equals_torchrl_sync_collectors(tmp_path, overrides):
    """Same process, same seed, same policy code: every entry equal, bit for bit (the same ops on
    the same rows in the same order; no cross-row or cross-kernel comparison)."""
    ref = batches(trainer(tmp_path, "sync", *overrides), 3)
    got = batches(trainer(tmp_path, "lean_sync", *overrides), 3)
    assert any(bool(b["next", "done"].any()) for b in ref)  # resets inside the batches
    for a, b in zip(ref, got, strict=True):
        a = a.exclude("collector")
        assert set(a.keys(True, True)) == set(b.keys(True, True))
        assert a.names == b.names
        for k in a.keys(True, True):
            assert a[k].dtype == b[k].dtype and a[k].shape == b[k].shape, k
            assert torch.equal(a[k], b[k]), k


def test_lean_worker_runs_the_in_process_rollout_and_reads_the_trainers_weights(tmp_path):
    """The worker's first batch is the in-process rollout from the same weights and seed; a change
    the trainer makes to its own weights in place (as the optimiser does) reaches the worker
    without a hand-over: the batch after next is collected with it throughout."""
    tr = trainer(tmp_path, "lean")
    reference = copy.deepcopy(tr.agent)
    col = tr.make_collector(3 * tr.frames_per_batch)
    try:
        it = iter(col)
        first = next(it)
        last = [m for m in tr.agent.value_net.modules() if isinstance(m, torch.nn.Linear)][-1]
        with torch.no_grad():
            last.weight.zero_()
            last.bias.fill_(1000.0)
        next(it)
        third = next(it)
        assert col.collect_s > 0
    finally:
        col.shutdown()
    assert not bool((first["state_value"] == 1000.0).any())
    # the second was under way when the weights changed: it may hold either
    assert bool((third["state_value"] == 1000.0).all())
    torch.manual_seed(tr.seed)  # the worker's seed (trainer seed + frames so far = 0)
    make = vector_env_factory(tr.cfg.env, tr.cfg.stressor, tr.a)
    rollout = LeanRollout(make(), reference, tr.a.rollout_len, tr.seed)
    buf = batch_buffer(tr.a.num_envs, tr.a.rollout_len, tr.obs_dim, first["action"].shape[-1],
                       reference)  # fmt: skip
    rollout.collect(buf)
    rollout.venv.close()
    for k in first.keys(True, True):
        torch.testing.assert_close(first[k], buf[k], rtol=0, atol=0, msg=str(k))


def test_lean_training_logs_the_collectors_own_time(tmp_path):
    tr = trainer(tmp_path, "lean", f"agent.total_frames={3 * 4 * 32}")
    tr.train()
    assert [r["frames"] for r in tr.log_rows] == [128, 256, 384]
    assert all(r["collector_s"] > 0 for r in tr.log_rows)
    sync = trainer(tmp_path, "sync", "agent.total_frames=128")
    sync.train()
    assert "collector_s" not in sync.log_rows[0]  # TorchRL's collector does not say


def test_a_failing_or_killed_worker_is_a_one_line_error(tmp_path):
    tr = trainer(tmp_path, "lean")
    kw = dict(obs_dim=tr.obs_dim, act_dim=6, num_envs=4, rollout_len=32, total_frames=256,
              seed=0, worker=True)  # fmt: skip
    col = LeanCollector(partial(int, "not-an-env"), tr.agent, **kw)
    try:
        with pytest.raises(EpistrapError, match="worker failed: ValueError: invalid literal"):
            next(iter(col))
    finally:
        col.shutdown()
    col = tr.make_collector(2 * tr.frames_per_batch)
    try:
        col.proc.kill()
        with pytest.raises(EpistrapError, match=r"worker died \(exit code -9\)"):
            next(iter(col))
    finally:
        col.shutdown()


@pytest.mark.parametrize(
    ("overrides", "why"),
    [
        (["agent=lru_ppo", "agent.collector=lean"], "agent.memory=lru steps through TorchRL"),
        (["agent.impl=torchrl", "agent.collector=lean_sync"], "agent.impl=torchrl runs TorchRL's"),
    ],
)
def test_lean_where_it_does_not_apply_is_a_one_line_error_before_training(tmp_path, overrides, why):
    cfg = compose_config("train", [*TINY, *overrides])
    with pytest.raises(EpistrapError, match=why):
        trainer_class(cfg.agent)(cfg, tmp_path)


def test_lean_refuses_a_trainer_with_its_own_loss(tmp_path):
    class OwnLoss(PPOTrainer):
        def make_loss(self):
            return super().make_loss()

    cfg = compose_config("train", [*TINY, "agent.collector=lean"])
    tr = OwnLoss(cfg, tmp_path)
    with pytest.raises(EpistrapError, match="brings its own loss or policy; use sync or async"):
        tr.make_collector(tr.frames_per_batch)


def test_unknown_collector_names_the_choices(tmp_path):
    with pytest.raises(EpistrapError, match="agent.collector='fast': expected one of sync, async"):
        trainer(tmp_path, "fast")
