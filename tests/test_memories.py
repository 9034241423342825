"""Memories: the LRU's parallel scan, stability and resets; every memory trains, evaluates with κ
and refuses another memory's checkpoint."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import torch

from epistrap.compose import compose_config
from epistrap.policy.lru import LRU, LRUModule, scan_linear
from epistrap.utils import EpistrapError

warnings.filterwarnings("ignore")
TINY = [
    "agent.num_envs=2",
    "agent.rollout_len=32",
    "agent.seq_len=16",
    "agent.num_minibatches=2",
    "agent.epochs=2",
    "agent.total_frames=128",
    "agent.checkpoint_interval=64",
    "progress=false",
]


def test_parallel_scan_equals_the_step_by_step_loop_also_across_resets():
    torch.manual_seed(0)
    lru = LRU(5, 7)
    x = torch.randn(3, 16, 5)
    h0 = torch.randn(3, 7, dtype=torch.cfloat)
    is_init = torch.zeros(3, 16, dtype=torch.bool)
    is_init[0, 6] = is_init[2, 0] = is_init[2, 11] = True
    y_par, h_par = lru(x, h0, is_init, parallel=True)
    y_seq, h_seq = lru(x, h0, is_init, parallel=False)
    torch.testing.assert_close(h_par, h_seq, rtol=1e-5, atol=1e-5)
    torch.testing.assert_close(y_par, y_seq, rtol=1e-5, atol=1e-5)
    # a reset at t=6 makes env 0's later states independent of h0 and of x before 6
    _, h_other = lru(torch.cat([torch.randn(3, 6, 5), x[:, 6:]], 1), torch.zeros_like(h0), is_init)
    torch.testing.assert_close(h_other[0, 6:], h_par[0, 6:], rtol=1e-5, atol=1e-5)
    a, b = torch.rand(2, 9, 4) + 0j, torch.randn(2, 9, 4) + 0j
    ref, h = [], torch.zeros(2, 4) + 0j
    for t in range(9):
        h = a[:, t] * h + b[:, t]
        ref.append(h)
    torch.testing.assert_close(scan_linear(a, b, torch.zeros(2, 4) + 0j), torch.stack(ref, 1))


def test_recurrence_stays_stable_after_training_steps():
    torch.manual_seed(1)
    lru = LRU(4, 8)
    opt = torch.optim.Adam(lru.parameters(), lr=0.5)
    for _ in range(20):  # large steps that push |λ| towards 1
        y, _ = lru(
            torch.randn(2, 12, 4),
            torch.zeros(2, 8, dtype=torch.cfloat),
            torch.zeros(2, 12, dtype=torch.bool),
        )
        loss = -y.pow(2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert (lru.lam().abs() < 1).all()


def test_lru_module_resets_its_state_at_is_init_in_sequential_mode():
    from tensordict import TensorDict

    torch.manual_seed(2)
    m = LRUModule(3, 6, in_keys=["obs", "s"], out_keys=["y", ("next", "s")])
    state = torch.randn(2, 1, 12)
    td = TensorDict(
        {"obs": torch.ones(2, 3), "s": state, "is_init": torch.tensor([[True], [False]])}, [2]
    )
    out = m(td)
    fresh = m(
        TensorDict(
            {
                "obs": torch.ones(2, 3),
                "s": torch.zeros(2, 1, 12),
                "is_init": torch.tensor([[True], [True]]),
            },
            [2],
        )
    )
    torch.testing.assert_close(out["y"][0], fresh["y"][0])  # env 0 ignored its old state
    assert not torch.allclose(out["y"][1], fresh["y"][1])  # env 1 carried its state
    assert out["next", "s"].shape == (2, 1, 12)


def _cfg(name, overrides):
    return compose_config(name, overrides)


@pytest.mark.parametrize("agent", ["lru_ppo", "gru_ppo"])
def test_memory_trains_two_iterations_evaluates_with_kappa_and_refuses_other_memories(
    tmp_path, agent
):
    from epistrap.evaluate import evaluate
    from epistrap.train import make_trainer, train

    train(_cfg("train", [*TINY, f"agent={agent}"]), tmp_path / "run")
    summary = evaluate(
        _cfg(
            "evaluate",
            [
                f"checkpoint={tmp_path / 'run' / 'checkpoint.pt'}",
                "+stressor=combined",
                "stressor.onset=20",
                "episodes=2",
                "env.max_episode_steps=60",
                "kappa.t_pre=30",
                "kappa.epochs=5",
                "progress=false",
            ],
        ),
        tmp_path / "eval",
    )
    assert summary["mu0"] is not None and np.isfinite(list(summary["R"].values())).all()
    with pytest.raises(EpistrapError, match="does not fit") as e:
        make_trainer(
            _cfg("train", [*TINY, f"resume={tmp_path / 'run' / 'checkpoint.pt'}"]),
            tmp_path / "lstm",
        )
    assert "\n" not in str(e.value)
