"""Rhythmic DMP: period estimation, fitting cycles, generating any length."""

from __future__ import annotations

import numpy as np
import pytest

from mocapdmp.core import DataError
from mocapdmp.dmp import RhythmicDMP, estimate_period, von_mises_basis, von_mises_centres, von_mises_width


def gait_like(T=400, dt=0.01, period=1.1, phase=0.0):
    t = np.arange(T) * dt
    w = 2 * np.pi / period
    a = 10 + 20 * np.sin(w * t + phase) + 5 * np.sin(2 * w * t + 0.3) + 2 * np.cos(3 * w * t)
    b = -5 + 15 * np.sin(w * t + phase + np.pi)  # the other leg, in anti-phase
    return np.stack([a, b], axis=1)


def test_period_estimate():
    for period in (0.8, 1.1, 1.37):
        y = gait_like(period=period)
        assert estimate_period(y, 0.01) == pytest.approx(period, rel=1e-5)
    noisy = gait_like() + np.random.default_rng(1).normal(scale=1.0, size=(400, 2))
    assert estimate_period(noisy, 0.01) == pytest.approx(1.1, rel=2e-3)


def test_period_needs_repetition():
    with pytest.raises(DataError, match="no period"):
        estimate_period(np.linspace(0, 1, 50)[:, None] ** 2, 0.01)


def test_von_mises_basis():
    c = von_mises_centres(8)
    h = von_mises_width(8)
    psi = von_mises_basis(np.array([0.0, np.pi / 8, 2 * np.pi]), c, h, normalise=False)
    assert psi[0, 0] == pytest.approx(1.0) and psi[1, 0] == pytest.approx(0.5)
    np.testing.assert_allclose(psi[0], psi[2])


def test_fits_and_walks_on():
    y = gait_like(T=400)
    d = RhythmicDMP(n_bases=25).fit_demos(y, 0.01)
    assert d.period_ == pytest.approx(1.1, rel=1e-5)
    out = d.rollout()
    assert np.sqrt(np.mean((out - y) ** 2)) < 0.02  # degrees on a 25-degree swing
    long = d.rollout(cycles=10)
    assert long.shape[0] == int(round(10 * d.period_ / 0.01)) + 1
    # it keeps walking: the last cycle is the first one again
    n = int(round(d.period_ / 0.01))
    np.testing.assert_allclose(long[-n:], long[-2 * n : -n], atol=0.05)
    assert np.ptp(long[-n:, 0]) == pytest.approx(np.ptp(y[:, 0]), rel=0.05)


def test_known_period_and_slower_cadence():
    y = gait_like(T=300)
    d = RhythmicDMP(n_bases=25, period=1.1).fit_demos(y, 0.01)
    slow = d.rollout(tau=2.0, cycles=3)
    assert estimate_period(slow, 0.01) == pytest.approx(2.2, rel=0.02)


def test_rhythmic_real_walk(cmu35_30fps):
    from mocapdmp.core import joint_channels

    m = cmu35_30fps[1]
    y = m.select(joint_channels(m.values, m.channels)).values
    d = RhythmicDMP(n_bases=20).fit_demos(y, 1 / 30)
    assert 0.9 < d.period_ < 1.3  # a gait cycle of subject 35 lasts about 1.1 s
    assert d.rollout(cycles=6).shape[0] > 6 * 30
