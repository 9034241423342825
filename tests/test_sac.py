"""The off-policy learner (agent=sac: epistrap/rl/sac*.py, epistrap/policy/sac_nets.py; #36): its
soft Bellman target on a
hand-computed two-state chain, the history window the same in training and evaluation, the
replay buffer through a checkpoint, resume continuing the log, a short run that trains and
evaluates, and one-line errors for what it does not do."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest
import torch
from hydra import compose, initialize_config_dir
from tensordict import TensorDict

from epistrap.config import register_configs
from epistrap.paths import conf_dir
from epistrap.policy.load import load_policy
from epistrap.rl.sac import REPLAY_FILE, SACTrainer, load_replay, replay_state
from epistrap.train import make_trainer, train
from epistrap.utils import EpistrapError

warnings.filterwarnings("ignore")
register_configs()
TINY = [
    "agent=sac", "agent.num_envs=2", "agent.rollout_len=50", "agent.total_frames=300",
    "agent.sac.learning_starts=100", "agent.sac.batch_size=16", "agent.sac.hidden=[16,16]",
    "agent.sac.buffer_size=1000", "agent.checkpoint_interval=100", "progress=false",
]  # fmt: skip


def cfg_of(*overrides):
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        return compose(config_name="train", overrides=[*TINY, *overrides])


def _constant_q(loss, values):
    """Every Q network j (and its target) outputs values[j] whatever its input."""
    params = loss.qvalue_network_params
    for name in list(params.keys(True, True)):
        if isinstance(name, tuple) and name[-1] == "weight":
            params.get(name).data.zero_()
        elif isinstance(name, tuple) and name[-1] == "bias":
            params.get(name).data.zero_()
    last_bias = sorted(k for k in params.keys(True, True) if k[-1] == "bias")[-1]
    params.get(last_bias).data.copy_(torch.tensor(values).reshape(-1, 1))
    loss.target_qvalue_network_params.update_(params.detach())


def test_soft_bellman_target_on_a_two_state_chain(tmp_path):
    """s0 -> s1 (r 1), s1 -> end (r 0.5, terminated), and a time-limit cut (r 0, truncated, not
    terminated: it bootstraps). Q_1 = 2, Q_2 = 3 everywhere, α ≈ 0, γ = 0.9: targets
    y = r + γ (1 − terminated) min_j Q'_j = 2.8, 0.5, 1.8; the critic loss is
    Σ_j mean_b (Q_j − y_b)² = (0.64 + 2.25 + 0.04) / 3 + (0.04 + 6.25 + 1.44) / 3."""
    trainer = SACTrainer(cfg_of("agent.gamma=0.9", "agent.sac.alpha_init=1e-12",
                                "agent.sac.history=1"), tmp_path)  # fmt: skip
    loss = trainer.loss_module
    _constant_q(loss, [2.0, 3.0])
    d = trainer.obs_dim
    obs = torch.tensor([[0.0] * d, [1.0] * d, [1.0] * d])
    td = TensorDict({
        "observation": obs, "action": torch.zeros(3, 6),
        "next": {"observation": obs.flip(0), "reward": torch.tensor([[1.0], [0.5], [0.0]]),
                 "done": torch.tensor([[False], [True], [True]]),
                 "terminated": torch.tensor([[False], [True], [False]])},
    }, batch_size=[3])  # fmt: skip
    out = loss(td)
    expected = (0.64 + 2.25 + 0.04) / 3 + (0.04 + 6.25 + 1.44) / 3
    assert float(out["loss_qvalue"]) == pytest.approx(expected, rel=1e-5)


def test_evaluated_actor_carries_the_training_window(tmp_path):
    """PolicyRunner steps the evaluated actor (norm → WindowMemory → head) one observation at a
    time; its greedy actions equal the head's on the windows training stores (zeros before the
    episode's first step, reset by is_init)."""
    train(cfg_of("agent.total_frames=100", "agent.sac.history=3"), tmp_path)
    runner = load_policy(tmp_path / "checkpoint.pt", obs_dim=17).runner(n_envs=2)
    head = SACTrainer(cfg_of("agent.sac.history=3"), tmp_path / "fresh")
    head.load_state_dict(torch.load(tmp_path / "checkpoint.pt", weights_only=False),
                         source=str(tmp_path / "checkpoint.pt"))  # fmt: skip
    rng = np.random.default_rng(0)
    obs = [rng.normal(size=(2, 17)).astype(np.float32) for _ in range(4)]
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    def greedy(window):
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            td = TensorDict(observation=torch.as_tensor(window), batch_size=[2])
            return head.agent.head(td)["action"].numpy()

    zeros = np.zeros((2, 17), np.float32)
    windows = [[zeros, zeros, obs[0]], [zeros, obs[0], obs[1]], [obs[0], obs[1], obs[2]]]
    for t, w in enumerate(windows):
        np.testing.assert_allclose(runner.act(obs[t]), greedy(np.concatenate(w, 1)), atol=1e-5)
    runner.reset(np.array([1]))  # env 1 starts a new episode: its window empties
    got = runner.act(obs[3])
    np.testing.assert_allclose(got[0], greedy(np.concatenate([obs[1], obs[2], obs[3]], 1))[0],
                               atol=1e-5)  # fmt: skip
    np.testing.assert_allclose(got[1], greedy(np.concatenate([zeros, zeros, obs[3]], 1))[1],
                               atol=1e-5)  # fmt: skip
    assert not any(k in str(runner.actor.in_keys) for k in ("theta", "privileged", "belief"))


def test_replay_buffer_round_trips_through_a_checkpoint_and_resume_continues_the_log(tmp_path):
    first = tmp_path / "run"
    train(cfg_of("agent.total_frames=200"), first)
    assert (first / REPLAY_FILE).is_file()
    saved = torch.load(first / REPLAY_FILE, weights_only=False)
    assert len(saved["rows"]) == 200 and saved["writer"]["_write_count"] == 200
    resumed = make_trainer(cfg_of(f"resume={first / 'checkpoint.pt'}"), first)
    assert len(resumed.buffer) == 200
    rows = resumed.buffer.storage.get(torch.arange(200))
    assert torch.equal(rows["observation"], saved["rows"]["observation"])
    assert torch.equal(rows["next", "reward"], saved["rows"]["next", "reward"])
    resumed.train()
    log = pd.read_csv(first / "train_log.csv")
    assert log.frames.tolist() == [100, 200, 300]  # the uninterrupted run's frames column
    assert log.wall_s.is_monotonic_increasing  # and its wall-clock goes on, not from 0
    assert log.loc[2, "replay_size"] == 300 and np.isfinite(log.loc[2, "loss_qvalue"])


def test_a_short_run_trains_and_its_checkpoint_evaluates(tmp_path):
    summary = train(cfg_of("+stressor=combined", "agent.prev_action=true",
                           "agent.sac.learning_starts=150"), tmp_path)  # fmt: skip
    assert summary["frames"] == 300 and summary["trainer"] == "sac"
    log = pd.read_csv(tmp_path / "train_log.csv")
    # gradient steps started after learning_starts: the losses, α and entropy are logged
    assert log.loss_actor.isna().tolist() == [True, False, False]
    assert (log.alpha.dropna() < 1.0).all()  # α tuned down from alpha_init 1
    eps = pd.read_csv(tmp_path / "train_episodes.csv")
    assert len(eps) == log.episodes.sum() and (eps.condition == "C4").all()
    from epistrap.envs import make_env
    from epistrap.evaluation.driver import run_conditions

    policy = load_policy(tmp_path / "checkpoint.pt", obs_dim=17)
    assert policy.inputs.names == ("prev_action",) and policy.input_width == 6
    cfg = compose_eval()
    episodes, _, _ = run_conditions(cfg, policy, conditions=["C1", "C4"], episodes=1,
                                    tau_low=0.2, tau_high=0.5, progress=False)  # fmt: skip
    assert len(episodes) == 2 and make_env is not None


def compose_eval():
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        return compose(config_name="evaluate", overrides=["+stressor=combined", "kappa=none",
                                                          "env.max_episode_steps=40"])  # fmt: skip


@pytest.mark.parametrize(
    "override, message",
    [("agent.normalize_obs=true", "agent=sac reads raw observations"),
     ("agent.sac.tau=0", "agent.sac.tau=0"),
     ("agent.collector=lean", "agent.collector='lean' is PPO's"),
     ("agent.belief_input=walker2d", "belief_input / belief_teacher / inputs are PPO's")],
)  # fmt: skip
def test_bad_sac_config_is_a_one_line_error(tmp_path, override, message):
    with pytest.raises(EpistrapError, match=message.replace("(", r"\(")):
        SACTrainer(cfg_of(override), tmp_path)


def test_replay_larger_than_the_buffer_is_refused(tmp_path):
    trainer = SACTrainer(cfg_of(), tmp_path)
    trainer.buffer.extend(TensorDict(observation=torch.zeros(50, 4), batch_size=[50]))
    small = SACTrainer(cfg_of("agent.sac.buffer_size=10"), tmp_path / "b")
    with pytest.raises(EpistrapError, match="holds 50 rows, agent.sac.buffer_size is 10"):
        load_replay(small.buffer, replay_state(trainer.buffer))
