"""agent.trainer=ppo_distil (epistrap/rl/distil.py): the gear signal the env marks, the expert's
actions the trainer computes, the behaviour-cloning term by hand, a short run that pulls the
policy toward its expert, resume from a PPO checkpoint, and one-line errors."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest
import torch
from tensordict import TensorDict

from epistrap.compose import compose_config
from epistrap.policy.checkpoint import load_checkpoint, save_checkpoint
from epistrap.policy.load import agent_of, load_policy
from epistrap.rl.distil import (
    EXPERT_ACTION,
    EXPERT_STEP,
    OTHER_ACTION,
    OTHER_STEP,
    DistilPPOTrainer,
    ExpertRunner,
    load_expert,
)
from epistrap.rl.torchrl_env import _make_agent_env
from epistrap.rl.trainer import PPOTrainer, trainer_class
from epistrap.utils import EpistrapError

warnings.filterwarnings("ignore")
TINY = [
    "agent.num_envs=2",
    "agent.rollout_len=32",
    "agent.seq_len=16",
    "agent.num_minibatches=2",
    "agent.epochs=2",
    "agent.checkpoint_interval=0",
    "agent.prev_action=true",
    "agent.collector=lean_sync",
    "progress=false",
    "+stressor=gear",
]


def cfg_of(*overrides):
    return compose_config("train", [*TINY, *overrides])


@pytest.fixture(scope="module")
def expert(tmp_path_factory) -> str:
    """A PPO policy on gear x0.6 from step 0 with the learner's inputs (barely trained), its
    action head's bias set so its greedy actions sit far from a fresh policy's (near 0)."""
    run = tmp_path_factory.mktemp("expert")
    PPOTrainer(cfg_of("stressor.onset=0", "agent.total_frames=128", "seed=3"), run).train()
    ckpt = load_checkpoint(run / "checkpoint.pt")
    (bias,) = [k for k in ckpt["actor"] if k.endswith(".bias") and ckpt["actor"][k].shape == (6,)]
    ckpt["actor"][bias] = torch.tensor([0.8, -0.8, 0.6, -0.6, 0.4, -0.4])
    save_checkpoint(run / "checkpoint.pt", **ckpt)
    return str(run / "checkpoint.pt")


def distil_cfg(expert: str, *overrides):
    return cfg_of("agent.trainer=ppo_distil", f"agent.distil.expert={expert}", *overrides)


@pytest.mark.parametrize("gear_below, on", [(0.75, 1.0), (0.5, 0.0)])
def test_gear_shifted_counts_the_steps_since_onset_and_reset_reports_the_last(gear_below, on):
    cfg = compose_config("train", ["+stressor=gear", "stressor.onset=3"])
    env = _make_agent_env(cfg.env, cfg.stressor, "C3", gear_below=gear_below)
    obs, info = env.reset(seed=0)
    assert info["gear_shifted"] == 0.0 and "privileged" not in info
    marks = [env.step(np.zeros(6))[4]["gear_shifted"] for _ in range(6)]
    assert marks == [0.0, 0.0, 0.0, on, 2 * on, 3 * on]  # nominal gear at steps 0-2, x0.6 from 3
    _, info = env.reset(seed=1)  # same-step autoreset: the reset carries the last step's count
    assert info["gear_shifted"] == 3 * on
    assert env.step(np.zeros(6))[4]["gear_shifted"] == 0.0  # the new episode starts unshifted
    env.close()


@pytest.mark.parametrize(
    "condition, counts",
    [
        ("C1", [0, 0, 0, 0, 0, 0]),
        ("C2", [0, 0, 1, 2, 3, 4]),  # the 3rd step returns o_3, the first masked observation
        ("C3", [0, 0, 0, 1, 2, 3]),  # the 4th applies a_3, the first delayed action
        ("C4", [0, 0, 1, 2, 3, 4]),  # either half counts
    ],
)
def test_sensing_shifted_counts_masked_or_delayed_steps(condition, counts):
    """combined: one masked angle (C2) and a 1-step action delay (C3) from onset 3."""
    cfg = compose_config("train", ["+stressor=combined", "stressor.onset=3"])
    env = _make_agent_env(cfg.env, cfg.stressor, condition, gear_below=0.75)
    _, info = env.reset(seed=0)
    assert info["sensing_shifted"] == 0.0
    marks = [env.step(np.zeros(6))[4] for _ in range(6)]
    assert [m["sensing_shifted"] for m in marks] == [float(c) for c in counts]
    assert all(m["gear_shifted"] == 0.0 for m in marks)  # no gear in this stressor
    _, info = env.reset(seed=1)  # same-step autoreset: the last step's count
    assert info["sensing_shifted"] == float(counts[-1])
    env.close()


def test_no_gear_signal_without_the_option():
    cfg = compose_config("train", ["+stressor=gear"])
    env = _make_agent_env(cfg.env, cfg.stressor, "C3")
    env.reset(seed=0)
    assert "gear_shifted" not in env.step(np.zeros(6))[4]
    env.close()


def test_the_expert_runner_carries_its_memory_across_batches_and_acts_as_the_policy(expert):
    """Greedy actions over 2 x 5 steps equal one pass over the 10 and the evaluator's runner
    (load_policy, which appends the previous action itself) on the same observations; an
    episode start restarts the memory."""
    ckpt = load_checkpoint(expert)
    agent = agent_of(ckpt, expert)
    gen = torch.Generator().manual_seed(0)
    env_obs = torch.randn(3, 10, int(ckpt["obs_dim"]) - 6, generator=gen)
    is_init = torch.zeros(3, 10, dtype=torch.bool)
    is_init[:, 0] = True
    is_init[1, 6] = True
    runner = load_policy(expert).runner(3)
    acts, prev = [], torch.zeros(3, 6)
    inputs = torch.zeros(3, 10, int(ckpt["obs_dim"]))
    for t in range(10):
        if t == 6:
            runner.reset([1])
            prev = prev.clone()
            prev[1] = 0.0  # the previous action is zeros at an episode start
        inputs[:, t] = torch.cat([env_obs[:, t], prev], -1)
        prev = torch.as_tensor(runner.act(env_obs[:, t].numpy()), dtype=torch.float32)
        acts.append(prev)
    whole = ExpertRunner(agent)(inputs, is_init)
    torch.testing.assert_close(torch.stack(acts, 1), whole, rtol=1e-5, atol=1e-5)
    halves = ExpertRunner(agent)
    split = [halves(inputs[:, :5], is_init[:, :5]), halves(inputs[:, 5:], is_init[:, 5:])]
    torch.testing.assert_close(torch.cat(split, 1), whole)
    carried = ExpertRunner(agent)(inputs[1:2, 6:], torch.zeros(1, 4, dtype=torch.bool))
    torch.testing.assert_close(carried, whole[1:2, 6:], rtol=1e-5, atol=1e-6)  # a fresh memory


def test_an_expert_may_read_a_leading_part_of_the_learners_inputs(expert):
    """An RMA teacher (observation + previous action + θ block) taught by a policy on
    observation + previous action: the expert reads the first columns, the rest is ignored."""
    ckpt = load_checkpoint(expert)
    wide = {"names": ["prev_action", "belief"], "env_obs_dim": 17}
    agent, width = load_expert(expert, wide, 6)
    assert width == int(ckpt["obs_dim"]) == 23
    gen = torch.Generator().manual_seed(1)
    inputs = torch.randn(2, 4, 23, generator=gen)
    is_init = torch.zeros(2, 4, dtype=torch.bool)
    is_init[:, 0] = True
    extra = torch.cat([inputs, torch.randn(2, 4, 9, generator=gen)], -1)
    torch.testing.assert_close(ExpertRunner(agent, width)(extra, is_init),
                               ExpertRunner(agent)(inputs, is_init))  # fmt: skip
    for names in ([], ["belief", "prev_action"]):
        with pytest.raises(EpistrapError, match="a leading part"):
            load_expert(expert, {"names": names, "env_obs_dim": 17}, 6)
    with pytest.raises(EpistrapError, match="observation 17"):
        load_expert(expert, {"names": ["prev_action"], "env_obs_dim": 11}, 6)


def test_the_bc_term_by_hand_counts_expert_steps_only(tmp_path, expert):
    tr = DistilPPOTrainer(distil_cfg(expert, "agent.distil.coeff=2.0"), tmp_path)
    act = torch.tensor([[[0.5, -0.5], [0.1, 0.2], [0.0, 0.0]]])  # learner's greedy, [1, 3, 2]
    target = torch.tensor([[[0.0, 0.0], [0.3, 0.2], [0.9, 0.9]]])
    mask = torch.tensor([[True, True, False]])
    mb = TensorDict({EXPERT_ACTION: target, EXPERT_STEP: mask}, [1, 3])
    got = tr.extra_losses(mb, {"loc": torch.atanh(act)})["distil"]
    by_hand = 2.0 * ((0.25 + 0.25) / 2 + (0.04 + 0.0) / 2) / 2  # step 2 is not the expert's
    assert got.item() == pytest.approx(by_hand, rel=1e-5)
    none = TensorDict({EXPERT_ACTION: target, EXPERT_STEP: torch.zeros_like(mask)}, [1, 3])
    assert tr.extra_losses(none, {"loc": torch.atanh(act)})["distil"].item() == 0.0


def test_a_second_expert_adds_its_own_term_on_its_own_steps(tmp_path, expert):
    """other_expert: a second term, weighted other_coeff, over the steps it marks only."""
    cfg = distil_cfg(expert, "agent.distil.coeff=2.0", f"agent.distil.other_expert={expert}",
                     "agent.distil.other_coeff=0.5")  # fmt: skip
    tr = DistilPPOTrainer(cfg, tmp_path)
    act = torch.tensor([[[0.5, -0.5], [0.1, 0.2], [0.0, 0.0]]])
    target = torch.tensor([[[0.0, 0.0], [0.3, 0.2], [0.9, 0.9]]])
    other = torch.tensor([[[0.5, 0.5], [0.1, 0.2], [0.0, 0.4]]])
    mb = TensorDict(
        {
            EXPERT_ACTION: target,
            EXPERT_STEP: torch.tensor([[False, True, False]]),
            OTHER_ACTION: other,
            OTHER_STEP: torch.tensor([[True, False, True]]),
        },
        [1, 3],
    )
    got = tr.extra_losses(mb, {"loc": torch.atanh(act)})
    assert got["distil"].item() == pytest.approx(2.0 * (0.04 + 0.0) / 2, rel=1e-5)
    by_hand = 0.5 * ((0.0 + 1.0) / 2 + (0.0 + 0.16) / 2) / 2  # step 1 is not the second's
    assert got["distil_other"].item() == pytest.approx(by_hand, rel=1e-5)


def test_the_two_experts_split_the_steps_around_the_shift(tmp_path, expert):
    """Onset 5, after_steps 3: the second expert's steps are those before the shift, the
    first's from its fourth step on, the three between belong to neither."""
    cfg = distil_cfg(expert, "stressor.onset=5", "agent.distil.after_steps=3",
                     f"agent.distil.other_expert={expert}")  # fmt: skip
    tr = DistilPPOTrainer(cfg, tmp_path / "a")
    col = tr.make_collector(tr.frames_per_batch)
    batch = tr.process_batch(next(iter(col)))
    col.shutdown()
    count = batch["step_count"].squeeze(-1)
    assert torch.equal(batch[OTHER_STEP], count < 5)
    assert torch.equal(batch[EXPERT_STEP], count >= 8)
    torch.testing.assert_close(batch[OTHER_ACTION], batch[EXPERT_ACTION])  # the same policy


def test_the_sensing_expert_takes_the_masked_or_delayed_steps_only(tmp_path, expert):
    """other_on=sensing under the combined stressor's C4 from onset 5 (no gear shift), after 2
    steps: the step from o_4 returns the first masked observation (count 1), so the second
    expert's steps are those taken from o_6 on; the gear expert has none."""
    tiny = [o for o in TINY if o != "+stressor=gear"]
    distil = [f"agent.distil.expert={expert}", f"agent.distil.other_expert={expert}",
              "agent.distil.other_on=sensing", "agent.distil.after_steps=2"]  # fmt: skip
    cfg = compose_config("train", [*tiny, "+stressor=combined", "stressor.onset=5",
                                   "agent.trainer=ppo_distil", *distil])  # fmt: skip
    tr = DistilPPOTrainer(cfg, tmp_path / "s")
    col = tr.make_collector(tr.frames_per_batch)
    batch = tr.process_batch(next(iter(col)))
    col.shutdown()
    count = batch["step_count"].squeeze(-1)
    assert torch.equal(batch[OTHER_STEP], count >= 6) and bool((count >= 6).any())
    assert not bool(batch[EXPERT_STEP].any())


def test_a_short_run_with_two_experts_logs_both_terms(tmp_path, expert):
    cfg = distil_cfg(expert, "stressor.onset=10", "agent.total_frames=128",
                     f"agent.distil.other_expert={expert}")  # fmt: skip
    trainer_class(cfg.agent)(cfg, tmp_path / "run").train()
    log = pd.read_csv(tmp_path / "run" / "train_log.csv")
    assert (log.other_share > 0).all() and (log.loss_distil_other > 0).all()
    assert (log.other_share + log.expert_share <= 1.0).all()


def _gap(tr: DistilPPOTrainer, batch) -> float:
    """Mean squared gap of the learner's greedy action to the batch's expert actions."""
    from torchrl.modules import set_recurrent_mode

    with torch.no_grad(), set_recurrent_mode(True):
        out = tr.fused_loss(tr.items(batch))
    return float((torch.tanh(out["loc"]) - tr.items(batch)[EXPERT_ACTION]).pow(2).mean())


def _gap_after_updates(tmp_path, expert, coeff: float, updates: int = 5) -> tuple[float, float]:
    cfg = distil_cfg(expert, "stressor.onset=0", f"agent.distil.coeff={coeff}")
    tr = DistilPPOTrainer(cfg, tmp_path / f"c{coeff}")
    col = tr.make_collector(tr.frames_per_batch)
    batch = tr.process_batch(next(iter(col)))
    col.shutdown()
    tr.estimate_advantages(batch)
    before = _gap(tr, batch)
    for _ in range(updates):
        tr.update(batch)
    return before, _gap(tr, batch)


def test_the_term_pulls_the_policy_toward_its_expert(tmp_path, expert):
    """Onset 0: every step is the expert's. Same seed, same first batch: with the term the gap
    to the expert's greedy actions shrinks; PPO alone (coeff 0) leaves it where it was."""
    before, pulled = _gap_after_updates(tmp_path, expert, 50.0)
    before0, alone = _gap_after_updates(tmp_path, expert, 0.0)
    assert before == pytest.approx(before0, rel=1e-4)
    assert pulled < 0.6 * before and alone > 0.8 * before


def test_a_short_run_logs_the_term_and_the_expert_share(tmp_path, expert):
    cfg = distil_cfg(expert, "stressor.onset=0", "agent.total_frames=192")
    trainer_class(cfg.agent)(cfg, tmp_path / "run").train()
    log = pd.read_csv(tmp_path / "run" / "train_log.csv")
    assert len(log) == 3 and (log.expert_share > 0.9).all() and (log.loss_distil > 0).all()
    assert not load_policy(tmp_path / "run" / "checkpoint.pt").reads_true_theta


@pytest.mark.parametrize("after_steps", [0, 3])
def test_onset_and_after_steps_split_the_expert_steps(tmp_path, expert, after_steps):
    cfg = distil_cfg(expert, "stressor.onset=5", f"agent.distil.after_steps={after_steps}")
    tr = DistilPPOTrainer(cfg, tmp_path / "a")
    col = tr.make_collector(tr.frames_per_batch)
    batch = tr.process_batch(next(iter(col)))
    col.shutdown()
    steps, count = batch[EXPERT_STEP], batch["step_count"].squeeze(-1)  # steps before this one
    first = 5 + after_steps  # a fresh policy falls within ~15 steps
    assert bool(steps[count >= first].all()) and not bool(steps[count < first].any())
    assert bool((count >= first).any())


def test_resume_starts_from_a_ppo_checkpoint(tmp_path, expert):
    cfg = distil_cfg(expert, "agent.total_frames=128")
    resumed = DistilPPOTrainer(cfg, tmp_path / "b")
    resumed.load_state_dict(load_checkpoint(expert), source=expert)  # written by trainer ppo
    assert resumed.frames == load_checkpoint(expert)["frames"]
    other = load_checkpoint(expert)
    other["config"]["agent"]["trainer"] = "maxinfo_ppo"  # not PPO's state: refused
    with pytest.raises(EpistrapError, match="trainer 'maxinfo_ppo'"):
        DistilPPOTrainer(cfg, tmp_path / "c").load_state_dict(other, source=expert)


@pytest.mark.parametrize(
    "overrides, needle",
    [
        (["agent.distil.expert="], "agent.distil.expert"),
        (["agent.collector=sync"], "agent.collector=sync"),
        (["agent.distil.coeff=-1"], "agent.distil.coeff=-1"),
        (["agent.distil.gear_below=1.5"], "agent.distil.gear_below=1.5"),
        (["agent.distil.after_steps=-2"], "agent.distil.after_steps=-2"),
        (["agent.prev_action=false"], "reads 23 inputs"),
        (["agent.distil.expert=/nope/checkpoint.pt"], "/nope/checkpoint.pt"),
        (["agent.distil.other_coeff=-1"], "agent.distil.other_coeff=-1"),
        (["agent.distil.other_expert=/nope/other.pt"], "/nope/other.pt"),
        (["agent.distil.other_on=masks"], "agent.distil.other_on='masks'"),
    ],
)
def test_bad_distil_config_is_a_one_line_error(tmp_path, expert, overrides, needle):
    cfg = distil_cfg(expert, *overrides)
    with pytest.raises(EpistrapError) as err:
        DistilPPOTrainer(cfg, tmp_path)
    assert needle in str(err.value) and "\n" not in str(err.value)
