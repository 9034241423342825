"""RMA's phase 1 (epistrap/belief/teacher.py): the true θ in the belief's feature format, a
training-only teacher that evaluate refuses (unless asked for the exact-θ upper bound,
oracle_theta=true: the teacher_theta block of epistrap/policy/inputs.py), and phase 2 resuming
it onto the belief."""

from __future__ import annotations

import numpy as np
import pytest

from epistrap.belief.conditioning import blank_posterior, load, n_features, policy_features
from epistrap.belief.teacher import oracle_posterior

BASE = ["+randomize=grid_single", "agent.prev_action=true", "agent.belief_input=walker2d",
        "agent.num_envs=2", "agent.rollout_len=64", "progress=false",
        "agent.collector=sync"]  # fmt: skip


def _teacher_env(dyn: str, onset: int = 5):
    from epistrap.compose import compose_config
    from epistrap.rl.torchrl_env import make_vector_env

    cfg = compose_config("train", ["+stressor=combined", f"+dynamics={dyn}",
                                   f"stressor.onset={onset}"])  # fmt: skip
    return make_vector_env(cfg.env, cfg.stressor, 1, "C4", "sync", None, False,
                           ("prev_action", "teacher_theta"), "walker2d")  # fmt: skip


@pytest.mark.parametrize(("dyn", "kind", "column"), [("mass1_5", "mass", "mass"),
                                                     ("delay2", "action_delay", None)])  # fmt: skip
def test_teacher_features_are_the_true_theta_in_the_belief_format(dyn, kind, column):
    belief = load("walker2d", obs_dim=17)
    spec = belief.spec
    venv = _teacher_env(dyn)
    obs, _ = venv.reset(seed=0)
    width = n_features(belief)
    assert obs.shape[1] == 17 + 6 + width  # o_t, a_{t-1}, then the features where the belief's go
    p_kind = obs[0, 23 : 23 + len(spec.dyn_kinds)]
    assert p_kind.tolist() == [1.0] + [0.0] * (len(spec.dyn_kinds) - 1)  # nominal before onset
    for _ in range(10):
        obs, *_ = venv.step(np.zeros((1, 6)))
    feats = obs[0, 23:]
    p_kind = feats[: len(spec.dyn_kinds)]
    assert p_kind[spec.dyn_kinds.index(kind)] == 1.0 and p_kind.sum() == 1.0
    template = blank_posterior(belief)
    names = list(template.scale_mean)
    if column is not None:  # log E[scale | kind] of the true kind is the true log-ratio, std 0
        j = len(spec.dyn_kinds) + 2 * names.index(column)
        assert feats[j] == pytest.approx(np.log(1.5), abs=1e-5) and feats[j + 1] == 0.0
    else:  # E[τ] in steps
        assert feats[len(spec.dyn_kinds) + 2 * len(names)] == pytest.approx(2.0)


def test_oracle_posterior_keeps_the_belief_format_and_no_evidence_columns():
    belief = load("walker2d", obs_dim=17)
    template = blank_posterior(belief)
    nominal = oracle_posterior(template, belief.spec, {}, first=True)
    a, b = policy_features(nominal), policy_features(template)
    assert a.shape == b.shape
    d = len(belief.spec.dyn_kinds)
    np.testing.assert_allclose(a[:, d : d + 2 * len(template.scale_mean)],
                               b[:, d : d + 2 * len(template.scale_mean)])  # fmt: skip


@pytest.fixture(scope="module")
def teacher_ckpt(tmp_path_factory):
    from epistrap.compose import compose_config
    from epistrap.train import train

    d = tmp_path_factory.mktemp("teacher")
    train(compose_config("train", [*BASE, "agent.belief_teacher=true",
                                   "agent.total_frames=128"]), d)  # fmt: skip
    return d / "checkpoint.pt"


def test_a_teacher_is_refused_by_evaluate_and_resumes_onto_the_belief(tmp_path, teacher_ckpt):
    import torch

    from epistrap.compose import compose_config
    from epistrap.evaluate import evaluate
    from epistrap.train import train
    from epistrap.utils import EpistrapError

    ckpt = teacher_ckpt
    ev = compose_config("evaluate", [f"checkpoint={ckpt}", "episodes=1", "kappa=none",
                                     "progress=false"])  # fmt: skip
    with pytest.raises(EpistrapError, match="privileged θ"):
        evaluate(ev, tmp_path / "eval")
    student = [*BASE, "agent.total_frames=256", f"resume={ckpt}"]
    train(compose_config("train", student), tmp_path / "student")
    first, second = (torch.load(p, weights_only=False) for p in
                     (ckpt, tmp_path / "student" / "checkpoint.pt"))  # fmt: skip
    assert second["obs_dim"] == first["obs_dim"] and not second["config"]["agent"]["belief_teacher"]
    assert second["frames"] > first["frames"]


def test_a_teacher_without_a_belief_format_is_a_one_line_error(tmp_path):
    from epistrap.compose import compose_config
    from epistrap.train import train
    from epistrap.utils import EpistrapError

    cfg = compose_config("train", ["agent.belief_teacher=true", "agent.total_frames=128",
                                   "progress=false"])  # fmt: skip
    with pytest.raises(EpistrapError, match="needs agent.belief_input"):
        train(cfg, tmp_path / "run")
    assert not (tmp_path / "run" / "checkpoint.pt").exists()


ORACLE = ["+stressor=combined", "+observation=mask3", "+dynamics=mass1_5", "stressor.onset=5",
          "env.max_episode_steps=20", "episodes=2", "kappa=none", "progress=false",
          "oracle_theta=true"]  # fmt: skip


def test_oracle_theta_hands_the_teacher_the_true_theta_of_each_row(tmp_path, teacher_ckpt,
                                                                   monkeypatch):  # fmt: skip
    import pandas as pd

    from epistrap.compose import compose_config
    from epistrap.evaluate import evaluate
    from epistrap.policy.inputs import TeacherTheta

    seen = []
    real = TeacherTheta.features

    def spy(self, *args):
        out = real(self, *args)
        seen.append(out.copy())
        return out

    monkeypatch.setattr(TeacherTheta, "features", spy)
    summary = evaluate(compose_config("evaluate", [f"checkpoint={teacher_ckpt}", *ORACLE]),
                       tmp_path / "eval")  # fmt: skip
    spec = load("walker2d", obs_dim=17).spec
    d, mass = len(spec.dyn_kinds), spec.dyn_kinds.index("mass")
    p_kind = np.stack(seen)[:, :, :d]  # [steps, rows (C1 e0, C1 e1, C2 .., C3 .., C4 ..), kinds]
    assert (p_kind[:6, :, 0] == 1.0).all()  # nominal up to and at the onset step's input
    late = p_kind[8]
    assert (late[:4, 0] == 1.0).all()  # C1 and C2: dynamics nominal
    assert (late[4:, mass] == 1.0).all()  # C3 and C4: the true mass shift
    eps = pd.read_csv(tmp_path / "eval" / "episodes.csv")
    assert set(eps["agent"]) == {eps["agent"].iloc[0]} and eps["agent"].iloc[0].endswith(
        "+oracle_theta"
    )
    assert summary["oracle_theta"] is True


def test_oracle_theta_in_a_batch_equals_alone(tmp_path, teacher_ckpt):
    import pandas as pd

    from epistrap.compose import compose_config
    from epistrap.evaluate import evaluate
    from epistrap.evaluate_batch import evaluate_batch

    cfgs = [compose_config("evaluate", [f"checkpoint={teacher_ckpt}", *ORACLE, f"seed={s}"])
            for s in (0, 1)]  # fmt: skip
    res = evaluate_batch([(c, tmp_path / f"b{i}") for i, c in enumerate(cfgs)])
    assert [r["status"] for r in res] == ["ok", "ok"]
    for i, c in enumerate(cfgs):
        evaluate(c, tmp_path / f"a{i}")
        a, b = (pd.read_csv(tmp_path / f"{k}{i}" / "episodes.csv") for k in "ab")
        np.testing.assert_allclose(a["return"], b["return"], rtol=1e-4)


def test_oracle_theta_refuses_what_is_not_a_teacher(tmp_path):
    from epistrap.compose import compose_config
    from epistrap.evaluate import evaluate
    from epistrap.utils import EpistrapError

    with pytest.raises(EpistrapError, match="not trained on the true θ"):
        evaluate(compose_config("evaluate", ["checkpoint=nominal", *ORACLE]), tmp_path / "a")
    with pytest.raises(EpistrapError, match="give it as checkpoint="):
        evaluate(compose_config("evaluate", ["agent_source=callable:math:sin", *ORACLE]),
                 tmp_path / "b")  # fmt: skip
    assert not (tmp_path / "a" / "episodes.csv").exists()
