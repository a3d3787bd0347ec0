"""The reconstruction baselines on tiny examples with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from mocapdmp.core import DataError
from mocapdmp.models.reconstruction.baselines import fill_interp, fill_mean, fill_nearest, fill_pca


def test_mean():
    train = np.array([[0.0, 10.0], [2.0, 30.0]])
    v = np.array([[5.0, 7.0], [6.0, 8.0]])
    obs = np.array([[True, False], [False, True]])
    np.testing.assert_array_equal(fill_mean(v, obs, train), [[5.0, 20.0], [1.0, 8.0]])


def test_nearest_uses_std_scaled_observed_channels():
    # channel 1 has a huge scale: unscaled distances would pick by it alone
    train = np.array([[0.0, 1000.0, 1.0], [1.0, 0.0, 2.0], [0.1, 0.0, 3.0]])
    v = np.array([[0.95, 900.0, np.nan]])
    obs = np.array([[True, True, False]])
    # scaled by std (0.45, 471, ...) frame 0 is nearer in channel 1; frame 1 in channel 0
    d = ((v[0, :2] - train[:, :2]) / train[:, :2].std(axis=0)) ** 2
    expected = train[np.argmin(d.sum(axis=1)), 2]
    assert fill_nearest(v, obs, train)[0, 2] == expected
    assert fill_nearest(v, np.zeros_like(obs), train)[0].tolist() == pytest.approx(train.mean(axis=0).tolist())


def test_pca_recovers_data_on_a_linear_subspace():
    rng = np.random.default_rng(0)
    basis = rng.normal(size=(2, 6))
    train = rng.normal(size=(300, 2)) @ basis + 0.001 * rng.normal(size=(300, 6))
    test = rng.normal(size=(20, 2)) @ basis
    obs = np.ones_like(test, dtype=bool)
    obs[:, [1, 4]] = False
    filled = fill_pca(test, obs, train, variance=0.99)
    np.testing.assert_allclose(filled, test, atol=0.02)
    np.testing.assert_array_equal(filled[obs], test[obs])


def test_interp_cubic_gap_and_held_edges():
    t = np.arange(20, dtype=float)
    y = (0.01 * t**3 - 0.2 * t**2 + t)[:, None]
    obs = np.ones_like(y, dtype=bool)
    obs[5:9] = False
    obs[17:] = False
    filled, held = fill_interp(y, obs)
    np.testing.assert_allclose(filled[5:9], y[5:9], atol=1e-9)  # a cubic spline is exact for a cubic
    np.testing.assert_array_equal(filled[17:, 0], y[16, 0])
    assert held == 3
    with pytest.raises(DataError, match="every frame"):
        fill_interp(y, np.zeros_like(obs))
