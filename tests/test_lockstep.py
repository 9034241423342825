"""Several jobs evaluated in one process (epistrap/evaluate_batch.py, evaluation/lockstep.py,
the ``hydra/launcher=batched`` chunks): each job's files equal the lone ``epistrap evaluate``'s
(within a tolerance where rows share a policy call: batch-invariant matmuls are not promised on
every CPU; bit for bit with ``fuse=False``), a job that fails fails alone, κ calls are shared
only where one estimator serves them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from epistrap.compose import compose_config
from epistrap.evaluate import evaluate
from epistrap.evaluate_batch import evaluate_batch
from epistrap.evaluation.envbatch import EnvBatch
from epistrap.evaluation.lockstep import FusedKappa
from epistrap.sweep.batched import chunks

SMALL = ["episodes=2", "trace_episodes=1", "env.max_episode_steps=40", "stressor.onset=10",
         "kappa.t_pre=30", "kappa.epochs=5", "progress=false"]  # fmt: skip
GRID = [("mask1", "delay1", 0), ("mask3", "mass1_5", 0), ("mask2", "gear0_6", 1)]


def _cfgs(grid=GRID, extra=()):
    return [
        compose_config(
            "evaluate",
            [
                "+stressor=combined",
                f"+observation={o}",
                f"+dynamics={d}",
                f"seed={s}",
                *SMALL,
                *extra,
            ],
        )  # fmt: skip
        for o, d, s in grid
    ]


def _same(a: Path, b: Path, exact: bool) -> None:
    for name in ("episodes.csv", "trace.csv"):
        x, y = pd.read_csv(a / name), pd.read_csv(b / name)
        assert list(x.columns) == list(y.columns) and x.shape == y.shape, name
        if exact:
            assert x.equals(y), name
            continue
        num = x.select_dtypes("number").columns
        assert x.drop(columns=num).equals(y.drop(columns=num)), name
        np.testing.assert_allclose(x[num].to_numpy(float), y[num].to_numpy(float),
                                   rtol=1e-4, atol=1e-5, equal_nan=True, err_msg=name)  # fmt: skip


@pytest.fixture(scope="module")
def alone(tmp_path_factory):
    d = tmp_path_factory.mktemp("alone")
    for i, cfg in enumerate(_cfgs()):
        evaluate(cfg, d / str(i))
    return d


@pytest.mark.parametrize("fuse", [True, False])
def test_a_batch_writes_what_each_job_writes_alone(tmp_path, alone, fuse):
    res = evaluate_batch([(c, tmp_path / str(i)) for i, c in enumerate(_cfgs())], fuse=fuse)
    assert [r["status"] for r in res] == ["ok"] * len(GRID)
    for i in range(len(GRID)):
        _same(alone / str(i), tmp_path / str(i), exact=not fuse)
    assert [r["configuration_id"] for r in res] == [
        "walker2d|mask:1|action_delay:1|seed0", "walker2d|mask:3|mass:1.5|seed0",
        "walker2d|mask:2|gear:0.6|seed1",
    ]  # fmt: skip
    assert all(r["wall_s"] > 0 and r["timing"]["env_steps"] > 0 for r in res)


def test_a_failing_job_fails_alone_in_a_batch(tmp_path, alone, monkeypatch):
    orig = EnvBatch.step

    def step(self, obs, act):
        if self.seed == 1:  # the third job: it fails inside the shared rollout
            raise RuntimeError("planted failure")
        return orig(self, obs, act)

    monkeypatch.setattr(EnvBatch, "step", step)
    bad_value = compose_config("evaluate", ["+stressor=combined", *SMALL, "episodes=1"])
    bad_value.episodes = 0  # fails while it is prepared
    items = [(c, tmp_path / str(i)) for i, c in enumerate(_cfgs())] + [(bad_value, tmp_path / "x")]
    res = evaluate_batch(items)
    assert [r["status"] for r in res[:2]] == ["ok", "ok"]
    assert isinstance(res[2], RuntimeError) and "planted failure" in str(res[2])
    assert "episodes=0" in str(res[3])
    for i in range(2):  # the others' results are the lone evaluation's
        _same(alone / str(i), tmp_path / str(i), exact=False)
    assert not (tmp_path / "2" / "summary.json").exists() and not (tmp_path / "x").exists()


def test_kappa_calls_are_shared_only_over_one_estimator(tmp_path, monkeypatch):
    """Jobs of one seed share a pre-trained estimator (one object per worker); another seed's,
    an online-learning estimator or a κ told by the belief keeps its own call."""
    groups = []
    orig = FusedKappa.groups

    def spy(evals):
        out = orig(evals)
        groups.append(out)
        return out

    monkeypatch.setattr(FusedKappa, "groups", staticmethod(spy))
    grid = [("mask1", "delay1", 0), ("mask3", "mass1_5", 0), ("mask2", "gear0_6", 1)]
    evaluate_batch([(c, tmp_path / str(i)) for i, c in enumerate(_cfgs(grid))])
    assert groups == [[[0, 1]]]
    groups.clear()
    evaluate_batch(
        [(c, tmp_path / f"d{i}") for i, c in enumerate(_cfgs(grid[:2], ["kappa=dual_ensemble"]))]
    )
    assert groups == [[]]


SHARE_GRID = [("mask1", "delay1", 0), ("mask1", "mass1_5", 0), ("mask3", "delay1", 0)]


def _steps(run_dir: Path, conditions) -> int:
    ep = pd.read_csv(run_dir / "episodes.csv")
    return int(ep.loc[ep.condition.isin(conditions), "length"].sum())


@pytest.mark.parametrize("share", [True, False])
def test_episodes_several_jobs_simulate_alike_are_simulated_once(tmp_path, share):
    """Job 1 repeats job 0's C1 and C2 (same mask), job 2 its C1 and C3 (same delay): with
    share_rows those rows are copied from job 0's, and every job still writes what it writes
    alone; without, every job simulates all its rows."""
    cfgs = _cfgs(SHARE_GRID)
    for i, c in enumerate(cfgs):
        evaluate(c, tmp_path / f"alone{i}")
    res = evaluate_batch([(c, tmp_path / str(i)) for i, c in enumerate(cfgs)], share_rows=share)
    for i in range(len(cfgs)):
        _same(tmp_path / f"alone{i}", tmp_path / str(i), exact=False)
    sim = [r["timing"]["simulated_steps"] for r in res]
    logical = [r["timing"]["env_steps"] for r in res]
    assert logical == [_steps(tmp_path / str(i), ["C1", "C2", "C3", "C4"]) for i in range(3)]
    if not share:
        assert sim == logical
        return
    assert sim == [logical[0], _steps(tmp_path / "1", ["C3", "C4"]),
                   _steps(tmp_path / "2", ["C2", "C4"])]  # fmt: skip


def test_rows_are_not_shared_where_dis_chooses_the_actions(tmp_path):
    """Under run-time DIS (regime=adaptive) a job's actions depend on its own κ: no sharing."""
    cfgs = _cfgs(SHARE_GRID[:2], ["regime=adaptive", "kappa=dual_ensemble"])
    res = evaluate_batch([(c, tmp_path / str(i)) for i, c in enumerate(cfgs)])
    assert [r["status"] for r in res] == ["ok", "ok"]
    assert all(r["timing"]["simulated_steps"] == r["timing"]["env_steps"] for r in res)


@pytest.mark.parametrize(
    "n,workers,batch,sizes",
    [(120, 2, 8, [8] * 8 + [7] * 6 + [4, 3, 4, 3]), (4, 2, 8, [1, 1, 1, 1]),
     (5, 2, 2, [2, 1, 1, 1]), (1, 4, 8, [1]), (9, 1, 4, [3, 3, 3]), (0, 2, 8, [])],
)  # fmt: skip
def test_chunks_cover_the_jobs_in_order_and_halve_the_last_round(n, workers, batch, sizes):
    parts = chunks(n, workers, batch)
    assert [len(p) for p in parts] == sizes
    assert [i for p in parts for i in p] == list(range(n))
