"""kappa/features.py against the paper's formulas written out by hand: acc_t, Δo_t, the edge
padding of the first two steps, the buffer limit, and the streaming history (#13)."""

from __future__ import annotations

import numpy as np

from epistrap.kappa.features import FeatureHistory, acceleration, buffer_features, episode_features


def _episode(T=6, d_o=2, d_a=1, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(T + 1, d_o)), rng.normal(size=(T, d_a))


def _by_hand(obs, act):
    rows, targets = [], []
    for t in range(len(act)):
        o_tm1 = obs[max(t - 1, 0)]
        o_tm2 = obs[max(t - 2, 0)]
        rows.append(np.r_[obs[t], obs[t] - 2 * o_tm1 + o_tm2, act[t]])
        targets.append(obs[t + 1] - obs[t])
    return np.array(rows), np.array(targets)


def test_acceleration_is_the_second_difference():
    # exact: small integers in float64
    assert np.array_equal(acceleration(np.array([5.0]), np.array([3.0]), np.array([2.0])), [1.0])


def test_episode_features_match_the_formulas_with_edge_padding():
    obs, act = _episode()
    x, y = episode_features(obs, act)
    xr, yr = _by_hand(obs, act)
    assert x.shape == (6, 5) and y.shape == (6, 2)
    np.testing.assert_allclose(x, xr)
    np.testing.assert_allclose(y, yr)
    assert np.all(x[0, 2:4] == 0.0)  # acc_0 = 0
    np.testing.assert_allclose(x[1, 2:4], obs[1] - obs[0])  # acc_1 = o_1 - o_0


def test_episode_features_shapes_and_degenerate_inputs():
    obs, act = _episode()
    x, y = episode_features(obs[:6], act)  # as many observations as actions: last action dropped
    np.testing.assert_allclose(x, _by_hand(obs[:6], act[:5])[0])
    assert len(y) == 5
    x1, y1 = episode_features(obs[:, 0], act[:, 0])  # 1-D inputs are one-dimensional signals
    assert x1.shape == (6, 3) and y1.shape == (6, 1)
    np.testing.assert_allclose(y1[:, 0], np.diff(obs[:, 0]))
    x2, y2 = episode_features(obs[:2], act[:1])  # one transition is one row
    np.testing.assert_allclose(x2, _by_hand(obs[:2], act[:1])[0])
    np.testing.assert_allclose(y2, obs[1:2] - obs[:1])
    xl, yl = episode_features(obs, act[:3])  # more observations than actions + 1: T = #actions
    np.testing.assert_allclose(xl, _by_hand(obs[:4], act[:3])[0])
    np.testing.assert_allclose(yl, np.diff(obs[:4], axis=0))
    xi, yi = episode_features(
        np.arange(8).reshape(4, 2), np.ones((3, 1), dtype=int)
    )  # integer inputs
    assert xi.dtype == yi.dtype == np.float64
    x0, y0 = episode_features(obs[:1], act)  # no successor for any action
    assert x0.shape == (0, 5) and y0.shape == (0, 2)
    xe, ye = episode_features(obs, act[:0])
    assert xe.shape == (0, 5) and ye.shape == (0, 2)


def test_buffer_features_concatenates_in_order_and_keeps_the_first_limit_rows():
    e1, e2, e3 = _episode(4, seed=1), _episode(5, seed=2), _episode(3, seed=3)
    x, y = buffer_features([e1[0], e2[0], e3[0]], [e1[1], e2[1], e3[1]])
    parts = [_by_hand(*e) for e in (e1, e2, e3)]
    np.testing.assert_allclose(x, np.concatenate([p[0] for p in parts]))
    np.testing.assert_allclose(y, np.concatenate([p[1] for p in parts]))
    xl, yl = buffer_features([e1[0], e2[0], e3[0]], [e1[1], e2[1], e3[1]], limit=6)
    np.testing.assert_allclose(xl, x[:6])
    np.testing.assert_allclose(yl, y[:6])
    xs, _ = buffer_features(
        [e1[0], e2[0], e3[0]], [e1[1], e2[1], e3[1]], limit=4
    )  # exactly one episode
    np.testing.assert_allclose(xs, parts[0][0])
    xe, ye = buffer_features([], [])
    assert xe.shape == (0, 0) and ye.shape == (0, 0)


def test_streaming_history_matches_the_batch_rule_per_env_and_resets():
    (o1, a1), (o2, a2) = _episode(6, d_a=2, seed=4), _episode(6, d_a=2, seed=5)
    hist = FeatureHistory(2, 2)
    assert hist.n_envs == 2 and hist.obs_dim == 2 and hist.fresh.all()
    ref1, ref2 = _by_hand(o1, a1)[0], _by_hand(o2, a2)[0]
    for t in range(3):
        peeked = hist.peek(np.stack([o1[t], o2[t]]), np.stack([a1[t], a2[t]]))
        out = hist.features(np.stack([o1[t], o2[t]]), np.stack([a1[t], a2[t]]))
        np.testing.assert_allclose(peeked, out)  # peek does not shift
        np.testing.assert_allclose(out[0], ref1[t])
        np.testing.assert_allclose(out[1], ref2[t])
    assert not hist.fresh.any()
    hist.reset_env(1)  # env 1 starts a new episode (o2 from its start), env 0 goes on
    assert hist.fresh.tolist() == [False, True]
    for t in range(3, 6):
        out = hist.features(np.stack([o1[t], o2[t - 3]]), np.stack([a1[t], a2[t - 3]]))
        np.testing.assert_allclose(out[0], ref1[t])
        np.testing.assert_allclose(out[1], ref2[t - 3])
    hist.reset()
    assert hist.fresh.all()
    out = hist.features(np.stack([o1[0], o2[0]]), np.stack([a1[0], a2[0]]))
    np.testing.assert_allclose(out, np.stack([ref1[0], ref2[0]]))
