"""agents/rollout.py: the step-by-step PolicyRunner carries each env's recurrent state, so its
actions equal the actor run over whole sequences in TorchRL's recurrent mode, with episode
restarts where ``reset(envs)`` put them (#13)."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Bounded
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.modules import set_recurrent_mode

from epistrap.compose import compose_config
from epistrap.policy.networks import build_agent
from epistrap.policy.runner import GreedyLSTMActor, PolicyRunner, recurrent_state_spec


def _actor(memory: str, obs_dim=5, act_dim=3):
    agent_cfg = compose_config("train", [f"agent={memory}_ppo", "agent.lstm_hidden=8"]).agent
    torch.manual_seed(0)
    agent = build_agent(
        agent_cfg,
        obs_dim,
        Bounded(low=-torch.ones(act_dim), high=torch.ones(act_dim), shape=(act_dim,)),
    )
    for p in agent.actor.parameters():  # a visible memory: larger recurrent weights than the init
        p.data.normal_(0, 0.5)
    return agent.actor.eval()


def _sequence_actions(actor, obs, is_init):
    spec = recurrent_state_spec(actor)
    n, T = obs.shape[:2]
    td = TensorDict(
        {
            "observation": obs,
            "is_init": is_init,
            **{
                k: spec[k].zero().expand(n, T, *spec[k].shape).clone()
                for k in spec.keys(True, True)
            },
        },
        batch_size=[n, T],
    )
    with (
        set_recurrent_mode(True),
        set_exploration_type(ExplorationType.DETERMINISTIC),
        torch.no_grad(),
    ):
        return actor(td)["action"]


@pytest.mark.parametrize("memory", ["lstm", "gru"])
def test_runner_actions_equal_the_actor_over_whole_sequences(memory):
    actor = _actor(memory)
    n, T, restart = 3, 12, 7
    obs = torch.randn(n, T, 5)
    is_init = torch.zeros(n, T, 1, dtype=torch.bool)
    is_init[:, 0] = True
    is_init[1, restart] = True  # env 1 starts a new episode at step 7
    runner = PolicyRunner(actor, n)
    assert (runner.fast is not None) == (memory == "lstm")  # the LSTM takes the fast path
    steps = []
    for t in range(T):
        if t == restart:
            runner.reset(np.array([1]))
        steps.append(torch.as_tensor(runner.act(obs[:, t].numpy())))
    got = torch.stack(steps, 1)
    ref = _sequence_actions(actor, obs, is_init)
    torch.testing.assert_close(got, ref, rtol=1e-5, atol=1e-5)
    # and the state matters: without the restart env 1 would act otherwise after step 7
    no_restart = _sequence_actions(
        actor, obs, is_init.clone().index_fill_(1, torch.tensor([restart]), False)
    )
    assert not torch.allclose(no_restart[1, restart:], ref[1, restart:], atol=1e-4)
    stateless = _sequence_actions(actor, obs, torch.ones(n, T, 1, dtype=torch.bool))
    assert not torch.allclose(stateless[:, 1:], ref[:, 1:], atol=1e-4)


def test_fast_path_is_only_for_the_greedy_lstm():
    assert GreedyLSTMActor.of(_actor("lstm")) is not None
    assert GreedyLSTMActor.of(_actor("gru")) is None
    assert PolicyRunner(_actor("lstm"), 2, deterministic=False).fast is None


def test_seeded_stochastic_runner_pairs_envs_with_the_same_seed():
    actor = _actor("lstm")
    obs = torch.randn(6, 5, generator=torch.Generator().manual_seed(0)).numpy()
    same = np.stack([obs[0]] * 3)  # three envs that see the same observations
    paired = PolicyRunner(actor, 3, deterministic=False, seeds=[11, 11, 12])
    unseeded = PolicyRunner(actor, 3, deterministic=False)
    for t in range(6):
        a = paired.act(same + t)
        # rows 0 and 1 draw the same noise, but the batched matmul need not give two rows the same
        # last bit (AVX-512 kernels do not): equal to float32 rounding, while another seed (row 2)
        # or a shared stream (below) moves the action by orders of magnitude more
        np.testing.assert_allclose(a[0], a[1], rtol=0, atol=1e-5)
        assert np.abs(a[0] - a[2]).max() > 1e-3
        b = unseeded.act(same + t)
        assert np.abs(b[0] - b[1]).max() > 1e-3  # one global stream: paired envs would drift apart
        assert np.all(np.abs(a) < 1.0)


def test_seeded_sample_is_the_distributions_rsample_with_the_same_normal_draw():
    actor = _actor("gru")
    runner = PolicyRunner(actor, 1, deterministic=False, seeds=[5])
    obs = torch.randn(1, 5)
    got = torch.as_tensor(runner.act(obs.numpy()))
    td = TensorDict(
        {
            "observation": obs,
            "is_init": torch.ones(1, 1, dtype=torch.bool),
            **{
                k: v.zero().expand(1, *v.shape).clone()
                for k, v in recurrent_state_spec(actor).items(True, True)
            },
        },
        batch_size=[1],
    )
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        td = actor(td)
        dist = actor.get_dist(td)
        eps = torch.randn(3, generator=torch.Generator().manual_seed(5))
        torch.manual_seed(123)
        normal = torch.randn(1, 3)
        torch.manual_seed(123)
        ref_global = dist.rsample()  # TorchRL's own sampler, fed the standard-normal draw `normal`
        x = td["loc"] + td["scale"] * normal
        for tr in dist.transforms:
            x = tr(x)
        torch.testing.assert_close(x, ref_global)  # the transform chain reproduces rsample ...
        x = td["loc"] + td["scale"] * eps
        for tr in dist.transforms:
            x = tr(x)
    torch.testing.assert_close(got, x)  # ... and the runner is that chain on its own draw
