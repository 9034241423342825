"""The shipped ``robust_gait`` family (#36): three training seeds of one recipe, each reading
the observation and its previous action only — the distillation experts it was trained beside and
the true θ never reach the shipped policy, and it evaluates with those experts gone."""

from __future__ import annotations

import pytest
import torch
from hydra import compose, initialize_config_dir

from epistrap import paths
from epistrap.config import register_configs
from epistrap.evaluate import evaluate

FAMILY = "robust_gait"
PRIVILEGED_WORDS = ("privileged", "theta", "qpos", "qvel", "vx", "cost", "nominal", "expert")


def _seeds() -> list[int]:
    return paths.family_seeds(FAMILY)


def test_the_family_ships_three_training_seeds_of_one_recipe():
    seeds = _seeds()
    assert len(seeds) == 3, seeds
    configs = []
    for seed in seeds:
        path, _ = paths.resolve_checkpoint(paths.agent_id(FAMILY, seed))
        ckpt = torch.load(path, weights_only=False)
        assert ckpt["config"]["seed"] == seed
        agent = ckpt["config"]["agent"]
        configs.append((agent["trainer"], agent["distil"]["coeff"], agent["distil"]["other_on"]))
    assert len(set(configs)) == 1, configs  # one recipe: the same trainer and anchors


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_shipped_seed_reads_no_privileged_input(seed):
    from epistrap.policy.load import load_policy

    if seed not in _seeds():
        pytest.fail(f"{FAMILY}@{seed} is not shipped")
    path, _ = paths.resolve_checkpoint(paths.agent_id(FAMILY, seed))
    ckpt = torch.load(path, weights_only=False)
    agent = ckpt["config"]["agent"]
    assert not agent.get("belief_input") and not agent.get("belief_teacher")
    assert agent["prev_action"] and ckpt["obs_dim"] == 17 + 6  # observation + previous action
    actor = load_policy(str(path), 17).actor
    keys = [str(k) for k in actor.in_keys]
    assert "observation" in keys
    assert not [k for k in keys if any(w in k for w in PRIVILEGED_WORDS)], keys


def test_a_shipped_seed_evaluates_without_its_training_experts(tmp_path):
    """Its config names the distillation experts' files (training only); with those paths
    pointing nowhere the agent still evaluates, so the shipped policy needs nothing beside it."""
    path, _ = paths.resolve_checkpoint(FAMILY)
    ckpt = torch.load(path, weights_only=False)
    for key in ("expert", "other_expert"):
        ckpt["config"]["agent"]["distil"][key] = str(tmp_path / f"no_{key}.pt")
    moved = tmp_path / "agent.pt"
    torch.save(ckpt, moved)
    register_configs()
    overrides = [f"checkpoint={moved}", "+stressor=combined", "stressor.onset=20", "episodes=1",
                 "env.max_episode_steps=60", "kappa.t_pre=30", "kappa.epochs=20",
                 "progress=false"]  # fmt: skip
    with initialize_config_dir(config_dir=str(paths.conf_dir()), version_base="1.3"):
        cfg = compose(config_name="evaluate", overrides=overrides)
    summary = evaluate(cfg, tmp_path / "run")
    assert summary["checkpoint_frames"] == ckpt["frames"]
    assert (tmp_path / "run" / "episodes.csv").is_file()
