"""LSTM-PPO training: smoke run files, resume, reproducibility, privileged isolation, bad input."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings

import pandas as pd
import pytest
import torch
from hydra import compose, initialize_config_dir

from epistrap.config import register_configs
from epistrap.paths import conf_dir
from epistrap.policy.checkpoint import load_checkpoint, save_checkpoint
from epistrap.policy.networks import build_agent
from epistrap.rl.torchrl_env import make_train_env
from epistrap.train import train
from epistrap.utils import EpistrapError

warnings.filterwarnings("ignore")
register_configs()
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


def cfg_of(*overrides):
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        return compose(config_name="train", overrides=[*TINY, *overrides])


def test_smoke_run_writes_checkpoint_log_and_summary(tmp_path):
    summary = train(cfg_of("+stressor=combined"), tmp_path)
    log = pd.read_csv(tmp_path / "train_log.csv")
    assert {"frames", "episode_return_mean", "episode_length_mean", "fps"} <= set(log.columns)
    assert log.frames.tolist() == [64, 128]
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert saved["frames"] == 128 and saved["condition"] == "C4" == summary["condition"]
    assert (
        saved["observation_stressor"] == "mask:1" and saved["dynamics_stressor"] == "action_delay:1"
    )
    assert saved["versions"]["torch"] == torch.__version__ and saved["versions"]["mujoco"]
    ckpt = load_checkpoint(tmp_path / "checkpoint.pt")
    assert ckpt["frames"] == 128 and ckpt["obs_dim"] == 17
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_resume_continues_from_saved_frame_count(tmp_path):
    first = tmp_path / "a"
    train(cfg_of(), first)
    second = tmp_path / "b"
    train(cfg_of(f"resume={first / 'checkpoint.pt'}", "agent.total_frames=256"), second)
    log = pd.read_csv(second / "train_log.csv")
    assert log.frames.tolist() == [64, 128, 192, 256]
    pd.testing.assert_frame_equal(log.iloc[:2], pd.read_csv(first / "train_log.csv"))
    assert load_checkpoint(second / "checkpoint.pt")["frames"] == 256


def test_resume_with_another_agent_shape_is_a_one_line_error(tmp_path):
    train(cfg_of(), tmp_path / "a")
    with pytest.raises(EpistrapError, match="does not fit") as e:
        train(
            cfg_of(f"resume={tmp_path / 'a' / 'checkpoint.pt'}", "agent.lstm_hidden=32"),
            tmp_path / "b",
        )
    assert "\n" not in str(e.value)


def test_same_seed_same_returns_and_losses(tmp_path):
    cols = ["frames", "episode_return_mean", "episode_length_mean", "loss_objective", "loss_critic"]
    logs = []
    for i in range(2):
        train(cfg_of("seed=7", "agent.collector=sync"), tmp_path / str(i))
        logs.append(pd.read_csv(tmp_path / str(i) / "train_log.csv")[cols])
    pd.testing.assert_frame_equal(logs[0], logs[1])
    train(cfg_of("seed=8"), tmp_path / "other")
    other = pd.read_csv(tmp_path / "other" / "train_log.csv")[cols]
    assert not other.equals(logs[0])


def test_policy_sees_only_observations_never_privileged():
    cfg = cfg_of("+stressor=combined")
    probe = make_train_env(cfg.env, cfg.stressor, cfg.agent)
    agent = build_agent(cfg.agent, 17, probe.action_spec)
    env = make_train_env(cfg.env, cfg.stressor, cfg.agent, primers=agent.primers())
    td = env.rollout(60, agent.policy, break_when_any_done=False)
    keys = {k if isinstance(k, str) else "/".join(k) for k in td.keys(True, True)}
    assert not [k for k in keys if "privileged" in k or "velocity" in k or "qpos" in k]
    external = {k for k in agent.policy.in_keys if not k.startswith("recurrent_state")}
    assert external == {"observation", "is_init"}
    # the policy input is the masked observation: dim 2 reads 0 from onset (t >= 50)
    assert torch.all(td["next", "observation"][:, 50:, 2] == 0)


@pytest.mark.parametrize("stressor", ["combined", "mass", "noise"])
def test_torchrl_check_env_specs_on_stressed_envs(stressor):
    from torchrl.envs.utils import check_env_specs

    cfg = cfg_of(f"+stressor={stressor}")
    probe = make_train_env(cfg.env, cfg.stressor, cfg.agent)
    agent = build_agent(cfg.agent, 17, probe.action_spec)
    check_env_specs(make_train_env(cfg.env, cfg.stressor, cfg.agent, primers=agent.primers()))


def test_checkpoint_write_is_atomic(tmp_path, monkeypatch):
    path = tmp_path / "checkpoint.pt"
    save_checkpoint(path, actor={}, critic={}, config={}, frames=1, obs_dim=17)

    def boom(obj, f, *a, **k):
        with open(f, "wb") as fh:
            fh.write(b"partial")
        raise OSError("disk full")

    monkeypatch.setattr(torch, "save", boom)
    with pytest.raises(OSError):
        save_checkpoint(path, actor={}, critic={}, config={}, frames=2, obs_dim=17)
    assert load_checkpoint(path)["frames"] == 1
    assert [p.name for p in tmp_path.iterdir()] == ["checkpoint.pt"]


def test_bad_checkpoints(tmp_path):
    with pytest.raises(EpistrapError, match="does not exist"):
        load_checkpoint(tmp_path / "nope.pt")
    bad = tmp_path / "corrupt.pt"
    bad.write_bytes(b"\x00garbage")
    with pytest.raises(EpistrapError, match="not a readable checkpoint"):
        load_checkpoint(bad)
    torch.save({"hello": 1}, tmp_path / "foreign.pt")
    with pytest.raises(EpistrapError, match="not an epistrap checkpoint"):
        load_checkpoint(tmp_path / "foreign.pt")


def run_cli(*args, cwd):
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    return subprocess.run(
        [sys.executable, "-m", "epistrap.cli", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        env=env,
    )


@pytest.mark.parametrize(
    "args, needle",
    [
        (["+stressor=wobbly"], "stressor='wobbly'"),
        (["+stressor=delay", "stressor.dynamics.0.steps=-1"], "steps=-1"),
        (["+stressor=masked", "stressor.observation.0.dims=[17]"], "contains 17"),
        (["+stressor=combined", "stressor.onset=-5"], "onset=-5"),
        (["resume=/nonexistent/checkpoint.pt"], "does not exist"),
        (["agent.fall_penalty=-1"], "agent.fall_penalty=-1.0: must be >= 0"),
        (["agent.gamma=1.5"], "agent.gamma=1.5: must be in (0, 1)"),
        (["agent.smooth_coeff=-0.5"], "agent.smooth_coeff=-0.5: must be >= 0"),
    ],
)
def test_cli_bad_input_one_line_nonzero_and_no_checkpoint(tmp_path, args, needle):
    run_dir = tmp_path / "run"
    r = run_cli("train", *TINY, f"hydra.run.dir={run_dir}", *args, cwd=tmp_path)
    assert r.returncode != 0
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert lines[-1].startswith("epistrap: error:") and needle in lines[-1], r.stderr
    assert "Traceback" not in r.stderr
    assert not (run_dir / "checkpoint.pt").exists()


def test_cli_corrupt_resume_checkpoint(tmp_path):
    bad = tmp_path / "checkpoint.pt"
    bad.write_text("not a checkpoint")
    r = run_cli("train", *TINY, f"hydra.run.dir={tmp_path / 'run'}", f"resume={bad}", cwd=tmp_path)
    assert (
        r.returncode != 0
        and "not a readable checkpoint" in r.stderr
        and "Traceback" not in r.stderr
    )


def test_cli_help_lists_commands_and_groups(tmp_path):
    r = run_cli("--help", cwd=tmp_path)
    assert r.returncode == 0
    for cmd in ("train", "evaluate", "multirun", "calibrate", "analyze"):
        assert cmd in r.stdout
    r = run_cli("train", "--help", cwd=tmp_path)
    assert (
        r.returncode == 0
        and "stressor:" in r.stdout
        and "combined" in r.stdout
        and "agent:" in r.stdout
    )


def test_async_collector_worker_uses_the_trainers_observation_normaliser():
    """The normaliser is a buffer of the policy: it must reach the collector process."""
    import copy

    from torchrl.collectors import Collector

    from epistrap.rl.torchrl_env import env_factory

    cfg = cfg_of()
    probe = make_train_env(cfg.env, None, cfg.agent)
    agent = build_agent(cfg.agent, 17, probe.action_spec)
    norm = agent.obs_norm
    make = env_factory(cfg.env, None, cfg.agent, agent.primers(), seed=0)
    collector = Collector(
        make, agent.policy, num_collectors=1, sync=False, frames_per_batch=64, total_frames=64 * 8
    )
    snapshots = [copy.deepcopy(norm)]  # the stats after each update pushed to the worker
    rows_with_pushed_stats = 0
    try:
        for batch in collector:
            obs, seen = batch["observation"], batch["observation_norm"]
            # async: a batch may be collected before the worker applies a push, or across one,
            # so count the rows normalised with some pushed stats and not with the initial ones
            if len(snapshots) > 1:
                pushed = torch.stack([torch.isclose(seen, s(obs)).all(-1) for s in snapshots[1:]])
                initial = torch.isclose(seen, snapshots[0](obs)).all(-1)
                rows_with_pushed_stats += int((pushed.any(0) & ~initial).sum())
            norm.update(obs)
            snapshots.append(copy.deepcopy(norm))
            collector.update_policy_weights_()
    finally:
        collector.shutdown()
    assert rows_with_pushed_stats > 0


def test_async_training_run_completes(tmp_path):
    train(cfg_of("agent.collector=async"), tmp_path)
    assert pd.read_csv(tmp_path / "train_log.csv").frames.tolist() == [64, 128]


# ---- agent.prev_action: the policy reads its own previous action (delay-aware input) ----
def test_previous_action_input_appends_the_last_action_and_zeros_after_reset():
    import numpy as np

    from epistrap.rl.torchrl_env import make_vector_env

    cfg = cfg_of()
    env = make_vector_env(dict(cfg.env), None, 1, inputs=("prev_action",))
    obs, _ = env.reset(seed=0)
    assert obs.shape == (1, 17 + 6) and env.single_observation_space.shape == (23,)
    assert not obs[0, 17:].any()
    a = np.linspace(-0.5, 0.5, 6)[None]
    obs2, *_ = env.step(a)
    assert np.allclose(obs2[0, 17:], a[0])
    obs3, _ = env.reset(seed=1)
    assert not obs3[0, 17:].any()


def test_prev_action_agent_trains_and_evaluates_with_its_last_actions(tmp_path):
    import numpy as np

    from epistrap.policy.load import load_policy
    from epistrap.policy.runner import PolicyRunner

    train(cfg_of("agent.prev_action=true"), tmp_path)
    ckpt = load_checkpoint(tmp_path / "checkpoint.pt")
    assert ckpt["obs_dim"] == 23
    assert ckpt["policy_inputs"] == {"names": ["prev_action"], "widths": [6], "belief": "",
                                     "env_obs_dim": 17}  # fmt: skip
    policy = load_policy(tmp_path / "checkpoint.pt", 17, "Walker2d-v5")  # env obs 17: accepted
    assert policy.input_width == 6
    obs = np.random.default_rng(0).normal(size=(2, 17)).astype(np.float32)
    runner = policy.runner(2)
    first = runner.act(obs)
    assert np.array_equal(runner.inputs.prev, first)
    # what the runner fed: obs + previous action, checked against the actor run by hand
    second = runner.act(obs)
    ref = PolicyRunner(policy.actor, 2)  # no inputs: feed the 23-dim input directly
    ref.act(np.concatenate([obs, np.zeros((2, 6), np.float32)], 1))
    assert np.allclose(ref.act(np.concatenate([obs, first], 1)), second, atol=1e-6)
    runner.reset(np.array([1]))
    assert not runner.inputs.prev[1].any() and runner.inputs.prev[0].any()
    with pytest.raises(EpistrapError, match="obs dim 17"):
        load_policy(tmp_path / "checkpoint.pt", 11, "Hopper-v5")


@pytest.mark.parametrize("scale", [False, True])
def test_fall_penalty_is_subtracted_at_terminations_only_before_scaling(tmp_path, scale):
    from epistrap.rl.trainer import PPOTrainer

    base = ["agent.collector=sync", f"agent.scale_rewards={str(scale).lower()}"]
    plain = PPOTrainer(cfg_of(*base), tmp_path / "plain")
    col = plain.make_collector(plain.frames_per_batch)
    batch = next(iter(col))
    col.shutdown()
    batch["next", "terminated"][0, 3] = True  # a fall
    batch["next", "truncated"][1, 7] = True  # a time limit: no penalty
    batch["next", "done"] = batch["next", "terminated"] | batch["next", "truncated"]
    shaped = PPOTrainer(cfg_of(*base, "agent.fall_penalty=50"), tmp_path / "shaped")
    r_plain = plain.process_batch(batch.clone())["next", "reward"]
    r_shaped = shaped.process_batch(batch.clone())["next", "reward"]
    if not scale:
        expected = batch["next", "reward"] - 50.0 * batch["next", "terminated"].float()
        torch.testing.assert_close(r_shaped, expected)
        assert float(r_shaped[1, 7]) == float(r_plain[1, 7])  # the truncated step keeps its reward
    else:  # the same running scaler, fed the shaped rewards: the fall step ends far lower
        assert float(r_shaped[0, 3]) < float(r_plain[0, 3]) - 1.0


def test_resume_by_a_shipped_agents_name_loads_its_checkpoint(tmp_path):
    from epistrap.paths import reference_checkpoint
    from epistrap.train import make_trainer

    tr = make_trainer(cfg_of("resume=nominal", "agent.num_envs=2"), tmp_path)
    ref = load_checkpoint(reference_checkpoint("nominal"))
    assert tr.frames == int(ref["frames"]) > 0
    for k, v in ref["actor"].items():
        torch.testing.assert_close(tr.agent.actor.state_dict()[k], v)


def test_library_chatter_stays_out_of_the_terminal_with_either_collector(tmp_path):
    """TorchRL's INFO lines (spec checks, the info reader's note) go to RUN/torchrl.log, from the
    trainer's process and the async collector's worker alike (#24)."""
    import subprocess
    import sys

    for collector in ("sync", "async"):
        run = tmp_path / collector
        cmd = [sys.executable, "-c", "from epistrap.cli import main; main()", "train",
               "agent.total_frames=256", "agent.num_envs=2", "agent.rollout_len=64",
               f"agent.collector={collector}", "+randomize=grid_single", "progress=false",
               f"hydra.run.dir={run}"]  # fmt: skip
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        assert out.returncode == 0, out.stderr[-500:]
        terminal = out.stdout + out.stderr
        assert "[INFO]" not in terminal and "check_env_specs" not in terminal, terminal[-500:]
        assert "check_env_specs succeeded" in (run / "torchrl.log").read_text()
