"""The structure next agents build on: a trainer variant by hooks only, registries, no import
circles."""

from __future__ import annotations

import ast
import warnings
from pathlib import Path

import pandas as pd
import pytest
import torch

from epistrap.compose import compose_config
from epistrap.policy.checkpoint import load_checkpoint
from epistrap.rl.trainer import PPOTrainer, register_trainer
from epistrap.train import make_trainer, train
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


def cfg_of(*overrides):
    return compose_config("train", [*TINY, *overrides])


# ---- the example variant: reward shaping + an extra loss term, the base trainer untouched ----
@register_trainer("shaped_ppo")
class ShapedPPO(PPOTrainer):
    """Control-cost shaping r -= c·|a|² before GAE, and an L2 penalty on the actor's weights."""

    ctrl_cost, l2 = 0.1, 1e-3

    def __init__(self, cfg, run_dir):
        super().__init__(cfg, run_dir)
        self.shaped_steps = 0  # variant state that a resume must restore

    def process_batch(self, batch):
        penalty = self.ctrl_cost * batch["action"].pow(2).sum(-1, keepdim=True)
        batch["next", "reward"] = batch["next", "reward"] - penalty
        self.shaped_steps += batch.numel()
        self.last_penalty = float(penalty.mean())
        return super().process_batch(batch)

    def extra_losses(self, minibatch, loss_td):
        return {"l2": self.l2 * sum(p.pow(2).sum() for p in self.agent.actor.parameters())}

    def on_iteration_end(self, batch, row):
        row["ctrl_penalty_mean"] = self.last_penalty

    def state_dict(self):
        return {**super().state_dict(), "shaped_steps": self.shaped_steps}

    def load_state_dict(self, state, source="checkpoint"):
        super().load_state_dict(state, source)
        self.shaped_steps = state["shaped_steps"]


def test_variant_shapes_rewards_adds_a_loss_trains_and_resumes(tmp_path):
    train(cfg_of("agent.trainer=shaped_ppo"), tmp_path / "a")
    log = pd.read_csv(tmp_path / "a" / "train_log.csv")
    assert log.frames.tolist() == [64, 128]
    assert (log.loss_l2 > 0).all() and (log.ctrl_penalty_mean > 0).all()
    ckpt = load_checkpoint(tmp_path / "a" / "checkpoint.pt")
    assert ckpt["shaped_steps"] == 128
    resumed = make_trainer(
        cfg_of(
            "agent.trainer=shaped_ppo",
            f"resume={tmp_path / 'a' / 'checkpoint.pt'}",
            "agent.total_frames=256",
        ),
        tmp_path / "b",
    )
    assert resumed.shaped_steps == 128 and resumed.frames == 128
    resumed.train()
    assert load_checkpoint(tmp_path / "b" / "checkpoint.pt")["shaped_steps"] == 256
    # the extra loss changed the learning: the same seed without the variant ends elsewhere
    train(cfg_of(), tmp_path / "plain")
    plain = load_checkpoint(tmp_path / "plain" / "checkpoint.pt")["actor"]
    # an inequality: rounding cannot hide a different run
    assert any(not torch.equal(plain[k], ckpt["actor"][k]) for k in plain)


def test_resume_restores_every_piece_of_trainer_state(tmp_path):
    first = make_trainer(cfg_of("seed=3"), tmp_path / "a")
    first.train()
    saved = load_checkpoint(tmp_path / "a" / "checkpoint.pt")
    again = make_trainer(
        cfg_of("seed=3", f"resume={tmp_path / 'a' / 'checkpoint.pt'}"), tmp_path / "b"
    )
    state = again.state_dict()
    for key in ("actor", "critic"):
        # exact: loaded from the checkpoint, the same bytes
        assert all(torch.equal(state[key][k], saved[key][k]) for k in saved[key])
    assert torch.equal(state["generator"], saved["generator"]) and torch.equal(
        state["torch_rng"], saved["torch_rng"]
    )
    assert state["reward_scaler"]["var"] == saved["reward_scaler"]["var"] != 1.0
    o_new, o_old = state["optim"]["state"], saved["optim"]["state"]
    assert o_old and all(torch.equal(o_new[i]["exp_avg"], o_old[i]["exp_avg"]) for i in o_old)
    assert state["frames"] == 128 and state["log_rows"] == saved["log_rows"]


def test_first_update_after_a_resume_equals_the_uninterrupted_one_on_the_same_batch(tmp_path):
    """Weights, Adam moments, the reward scaler and the minibatch generator all shape the next
    update: a resume that dropped any of them gives other losses or other weights here."""
    first = make_trainer(cfg_of("seed=3"), tmp_path / "a")
    first.train()
    resumed = make_trainer(
        cfg_of("seed=3", f"resume={tmp_path / 'a' / 'checkpoint.pt'}"), tmp_path / "b"
    )
    collector = first.make_collector(first.frames_per_batch)
    batch = next(iter(collector)).clone()
    collector.shutdown()
    out = []
    for trainer in (first, resumed):
        torch.manual_seed(
            0
        )  # the same entropy draws for both (the torch RNG state is checked above)
        metrics = trainer.update(trainer.process_batch(batch.clone()))
        out.append((metrics, [p.detach().clone() for p in trainer.parameters()]))
    # exact: one process, the same batch, state, shapes and torch seed: the same ops in order
    assert out[0][0] == out[1][0] and out[0][0]["loss_objective"] != 0.0
    assert all(torch.equal(a, b) for a, b in zip(out[0][1], out[1][1], strict=False))


def test_resume_with_another_trainer_is_a_one_line_error(tmp_path):
    train(cfg_of(), tmp_path / "a")
    with pytest.raises(EpistrapError, match="trainer 'ppo'") as e:
        make_trainer(
            cfg_of("agent.trainer=shaped_ppo", f"resume={tmp_path / 'a' / 'checkpoint.pt'}"),
            tmp_path / "b",
        )
    assert "\n" not in str(e.value)


def test_train_log_has_the_ppo_diagnostics(tmp_path):
    from epistrap.contracts import TRAIN_LOG_COLUMNS

    train(cfg_of(), tmp_path)
    log = pd.read_csv(tmp_path / "train_log.csv")
    assert set(TRAIN_LOG_COLUMNS) <= set(log.columns)
    assert log.clip_fraction.between(0, 1).all() and (log.entropy.abs() > 0).all()
    assert log.kl_approx.abs().max() < 1.0 and (log.explained_variance <= 1).all()


@pytest.mark.parametrize(
    "override, needle",
    [
        ("kappa=ensemble", "kappa=ensemble: epistrap train runs no kappa estimator"),
        ("regime=adaptive", "a plain PPO agent does not act on regimes while it learns"),
        ("regime.tau_low=0.3", "regime.tau_low=0.3"),
        ("agent.trainer=nope", "agent.trainer='nope'"),
        ("agent.memory=tape", "agent.memory='tape'"),
    ],
)
def test_config_accepted_but_ignored_fails(tmp_path, override, needle):
    with pytest.raises(EpistrapError, match=needle.replace("(", r"\(")):
        make_trainer(cfg_of(override), tmp_path).train()


# ---- registries ----
def test_perturbation_registry_owns_every_kind_and_a_new_kind_needs_no_other_edit():
    import gymnasium as gym

    from epistrap.envs import (
        PERTURBATIONS,
        Perturbation,
        half_names,
        make_env,
        register_perturbation,
        stressor_summary,
    )
    from epistrap.utils.config import get

    assert {k for k, v in PERTURBATIONS.items() if v.half == "dynamics"} >= {
        "action_delay",
        "mass",
        "friction",
        "gear",
        "gravity",
    }

    class Flip(gym.ObservationWrapper):
        def __init__(self, env, onset):
            super().__init__(env)
            self.t, self.onset = 0, onset

        def reset(self, **kw):
            self.t = 0
            return super().reset(**kw)

        def step(self, a):
            self.t += 1
            return super().step(a)

        def observation(self, o):
            return -o if self.t >= self.onset else o

    @register_perturbation
    class FlipSigns(Perturbation):
        kind, half = "flip_test", "observation"

        def describe(self, p, env_cfg):
            return "flip_test"

        def wrap(self, env, p, env_cfg, onset):
            return Flip(env, onset)

        def masked_dims(self, p, env_cfg):
            return [0]

    try:
        env_cfg = {
            "name": "walker2d",
            "gym_id": "Walker2d-v5",
            "max_episode_steps": 100,
            "joint_angle_dims": [2],
        }
        st = {"onset": 1, "observation": [{"kind": "flip_test"}], "dynamics": [], "condition": "C2"}
        assert half_names(st, env_cfg) == ("flip_test", "none")
        assert stressor_summary(st, env_cfg, 17, "C2")["masked_dims"] == [0]
        env = make_env(env_cfg, st)
        o0, _ = env.reset(seed=0)
        o1 = env.step(env.action_space.sample() * 0)[0]
        assert (o1 * o0 <= 0).sum() > 8  # flipped from the onset step on
        assert get(st, "onset") == 1
    finally:
        PERTURBATIONS.pop("flip_test")


def test_kappa_registry_capabilities_drive_evaluate():
    from epistrap.kappa import ESTIMATORS, DualEnsembleEstimator, KappaEstimator

    assert (
        ESTIMATORS["ensemble"] is KappaEstimator
        and ESTIMATORS["dual_ensemble"] is DualEnsembleEstimator
    )
    assert not KappaEstimator.has_online_part and DualEnsembleEstimator.has_online_part
    assert DualEnsembleEstimator.gives_info_gain and not KappaEstimator.gives_info_gain
    src = (Path(__file__).resolve().parents[1] / "epistrap" / "evaluate.py").read_text()
    assert "dual_ensemble" not in src and "KappaEstimator" not in src


def test_import_epistrap_registers_the_gym_ids_without_mujoco_or_torch():
    import subprocess
    import sys

    code = (
        "import sys, epistrap, gymnasium as gym; print('epistrap/Hopper-C3-v0' in gym.registry, "
        "'torch' in sys.modules, 'mujoco' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.split() == ["True", "False", "False"], out.stderr


def _import_graph():
    """module -> modules of epistrap it imports (top-level *and* inside functions); an edge goes to
    the exact module named (``from epistrap.envs import stressors`` -> epistrap.envs.stressors)."""
    root = Path(__file__).resolve().parents[1] / "epistrap"
    mods = {}
    for p in root.rglob("*.py"):
        parts = list(p.relative_to(root.parent).with_suffix("").parts)
        mods[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = p
    graph = {}
    for m, p in mods.items():
        out = set()
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and not node.level:
                out |= {
                    f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in mods else node.module
                    for a in node.names
                }
            elif isinstance(node, ast.Import):
                out |= {a.name for a in node.names}
        graph[m] = {t for t in out if t in mods and t != m}
    return graph


def test_no_module_imports_another_that_imports_it_back():
    graph = _import_graph()
    assert len(graph) > 40
    # depth-first search for any cycle, reporting its path
    state, path = {}, []

    def visit(m):
        state[m] = 1
        path.append(m)
        for t in sorted(graph[m]):
            if state.get(t) == 1:
                raise AssertionError(" -> ".join(path[path.index(t) :] + [t]))
            if t not in state:
                visit(t)
        path.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert "epistrap.cli" not in set().union(*graph.values())  # nothing imports the dispatcher


# ---- one rollout engine ----
def test_policy_runner_takes_state_keys_from_primers_and_fast_path_equals_torchrl():
    import numpy as np

    from epistrap.paths import reference_checkpoint
    from epistrap.policy.load import load_policy
    from epistrap.policy.runner import GreedyLSTMActor, PolicyRunner

    actor = load_policy(reference_checkpoint()).actor
    fast, slow = PolicyRunner(actor, 4), PolicyRunner(actor, 4)
    slow.fast = None
    assert isinstance(fast.fast, GreedyLSTMActor)
    assert set(fast.state) == {"recurrent_state_h_actor", "recurrent_state_c_actor"}
    assert fast.state["recurrent_state_h_actor"].shape == (4, 1, 64)
    rng = np.random.default_rng(0)
    first = None
    for t in range(30):
        if t == 12:  # new episodes in two envs mid-run
            fast.reset(np.array([0, 2]))
            slow.reset(np.array([0, 2]))
        obs = rng.normal(size=(4, 17)).astype(np.float32)
        a, b = fast.act(obs), slow.act(obs)
        # the same modules on the same [4, 1, F] inputs, but two code paths (the fast one and
        # TorchRL's wrappers) that no contract keeps bitwise equal across kernels and versions:
        # float32 rounding apart; a wrong state or op differs by orders of magnitude more
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-6, err_msg=str(t))
        for k in fast.state:
            torch.testing.assert_close(fast.state[k], slow.state[k], rtol=0, atol=1e-6)
        first = a if first is None else first
    # the state is carried: the same observation after 30 steps gives another action than at t = 0
    again = PolicyRunner(actor, 4)
    obs0 = np.zeros((4, 17), np.float32)
    a0 = again.act(obs0)
    for _ in range(20):
        again.act(rng.normal(size=(4, 17)).astype(np.float32))
    assert not np.allclose(again.act(obs0), a0)
    again.reset()
    # exact: the same runner, input and shapes after a full reset
    assert np.array_equal(again.act(obs0), a0)  # ... and a full reset forgets it


def test_mlp_agent_runs_through_the_same_runner(tmp_path):
    import numpy as np

    from epistrap.policy.load import load_policy

    train(cfg_of("agent=mlp_ppo"), tmp_path)
    policy = load_policy(tmp_path / "checkpoint.pt")
    runner, agent_cfg = policy.runner(3), policy.agent_cfg
    assert runner.state == {} and runner.fast is None and not agent_cfg.recurrent
    assert runner.act(np.zeros((3, 17), np.float32)).shape == (3, 6)
