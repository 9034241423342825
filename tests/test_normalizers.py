"""agents/normalizers.py against numpy: merged moments equal the moments of the concatenated
data, the observation normaliser's running statistics and output, and the return scaler's
discounted-return statistics (#13)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from epistrap.policy.normalizers import RunningObsNorm, RunningReturnScaler, merge_moments


def test_merge_moments_equals_the_moments_of_all_the_data():
    rng = np.random.default_rng(0)
    a, b = rng.normal(2.0, 3.0, 50), rng.normal(-1.0, 0.5, 7)
    m, v, n = merge_moments(a.mean(), a.var(), a.size, b.mean(), b.var(), b.size)
    both = np.r_[a, b]
    assert (m, v, n) == (pytest.approx(both.mean()), pytest.approx(both.var()), 57)
    mt, vt, nt = merge_moments(
        torch.tensor(a.mean()),
        torch.tensor(a.var()),
        torch.tensor(50.0),
        torch.tensor(b.mean()),
        torch.tensor(b.var()),
        7,
    )
    assert (
        float(mt) == pytest.approx(both.mean())
        and float(vt) == pytest.approx(both.var())
        and float(nt) == 57
    )


def test_running_obs_norm_tracks_numpy_over_batches_and_normalises_with_clipping():
    rng = np.random.default_rng(1)
    norm = RunningObsNorm(3, clip=4.0)
    assert norm(torch.ones(3)).tolist() == pytest.approx([1.0] * 3)  # prior: mean 0, var 1
    batches = [rng.normal([0.0, 5.0, -2.0], [1.0, 2.0, 0.1], size=(n, 3)) for n in (40, 13, 90)]
    for x in batches:
        norm.update(torch.as_tensor(x, dtype=torch.float32).reshape(-1, 1, 3))  # any leading shape
    data = np.concatenate(batches)
    prior = 1e-4  # the initial pseudo-count at mean 0, var 1
    mean = data.sum(0) / (len(data) + prior)
    var = ((data - mean) ** 2).sum(0) / (len(data) + prior) + prior * (mean**2 + 1.0) / (
        len(data) + prior
    )
    np.testing.assert_allclose(norm.mean.numpy(), mean, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(norm.var.numpy(), var, rtol=1e-4)
    assert float(norm.count) == pytest.approx(len(data) + prior)
    obs = torch.tensor([[0.5, 5.0, -1.0]])
    expect = np.clip((obs.numpy() - mean) / np.sqrt(var + 1e-8), -4.0, 4.0)
    np.testing.assert_allclose(norm(obs).numpy(), expect, rtol=1e-4, atol=1e-6)  # float32 buffers
    assert float(norm(obs)[0, 2]) == 4.0  # clipped: 1.0 above the mean is ~10 sd
    sd = norm.state_dict()
    assert set(sd) == {"mean", "var", "count"}  # travels with the weights


def test_return_scaler_divides_by_the_std_of_the_discounted_return():
    gamma = 0.9
    scaler = RunningReturnScaler(gamma)
    reward = torch.tensor([[[1.0], [2.0], [3.0]], [[0.5], [0.5], [4.0]]])
    done = torch.tensor([[[False], [True], [False]], [[False], [False], [False]]])
    out = scaler(reward, done)
    rets = np.array(
        [[1.0, 1 * 0.9 + 2.0, 3.0], [0.5, 0.5 * 0.9 + 0.5, (0.5 * 0.9 + 0.5) * 0.9 + 4.0]]
    )
    m, v, n = merge_moments(0.0, 1.0, 1e-4, rets.mean(), rets.var(), rets.size)
    assert (scaler.mean, scaler.var, scaler.count) == (
        pytest.approx(m),
        pytest.approx(v),
        pytest.approx(n),
    )
    np.testing.assert_allclose(out.numpy(), reward.numpy() / (np.sqrt(v) + 1e-8), rtol=1e-6)
    # the running return carries over to the next batch (reset only where an episode ended)
    assert scaler.ret[:, 0].tolist() == pytest.approx([0.0 * 0 + 3.0, rets[1, 2]])
    twin = RunningReturnScaler(gamma)
    twin.load_state_dict(scaler.state_dict())
    nxt = torch.tensor([[[1.0]], [[1.0]]])
    np.testing.assert_allclose(
        twin(nxt, torch.zeros_like(nxt, dtype=torch.bool)).numpy(),
        scaler(nxt, torch.zeros_like(nxt, dtype=torch.bool)).numpy(),
    )


def test_raw_tail_columns_pass_unnormalised_and_the_rest_are_normalised():
    norm = RunningObsNorm(5, raw_tail=2)
    x = torch.randn(1000, 5) * 3.0 + 7.0
    norm.update(x)
    z = norm(x)
    torch.testing.assert_close(z[:, 3:], x[:, 3:])  # the features, as they are
    assert z[:, :3].mean(0).abs().max() < 0.05 and (z[:, :3].std(0) - 1).abs().max() < 0.05
    assert set(norm.state_dict()) == set(RunningObsNorm(5).state_dict())


def test_norm_features_false_trains_and_leaves_the_teacher_columns_raw(tmp_path):
    from epistrap.compose import compose_config
    from epistrap.policy.checkpoint import load_checkpoint
    from epistrap.train import train
    from epistrap.utils import EpistrapError

    base = ["+randomize=grid_single", "agent.prev_action=true", "agent.num_envs=2",
            "agent.rollout_len=64", "progress=false", "agent.collector=sync",
            "agent.total_frames=128", "agent.norm_features=false"]  # fmt: skip
    with pytest.raises(EpistrapError, match="norm_features=false: needs agent.belief_input"):
        train(compose_config("train", base), tmp_path / "bad")
    cfg = compose_config(
        "train", [*base, "agent.belief_input=walker2d", "agent.belief_teacher=true"]
    )
    train(cfg, tmp_path / "run")
    from epistrap.policy.load import load_policy

    actor = load_policy(tmp_path / "run" / "checkpoint.pt", 17, oracle_theta=True).actor
    norm = actor.module[0].module[0].module
    assert norm.raw_tail == 32 and load_checkpoint(tmp_path / "run" / "checkpoint.pt")
    ckpt = tmp_path / "run" / "checkpoint.pt"
    resumed = [*base, "agent.belief_input=walker2d", "agent.norm_features=true",
               "agent.total_frames=256", f"resume={ckpt}"]  # fmt: skip
    with pytest.raises(EpistrapError, match="trained with agent.norm_features=False"):
        train(compose_config("train", resumed), tmp_path / "resumed")
