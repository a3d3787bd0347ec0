"""Tempo against exact answers: the period of a trial's length, the shape a period implies, the joint draw."""

from __future__ import annotations

import numpy as np
import pytest

from mocapdmp.core import ConfigError
from mocapdmp.dmp.tempo import REACH, RIDGE, Tempo


def test_a_trial_of_another_length_gets_the_period_of_the_same_number_of_cycles():
    dt = 1 / 30
    periods = np.array([1.0, 1.1, 0.9, 1.2])
    lengths = 3.0 * periods / dt + 1  # every demonstration holds exactly 3 cycles
    tempo = Tempo.fit(np.zeros((4, 0)), periods, lengths, dt)
    assert tempo.log_cycles == pytest.approx(np.log(3.0)) and tempo.log_cycles_std == pytest.approx(0.0, abs=1e-12)
    for warp in (0.8, 1.2):  # a trial resampled to another length keeps its cycles: its period scales with it
        n = int(round(3.0 * 1.0 * warp / dt)) + 1
        assert tempo.period_for_length(n, dt) == pytest.approx(warp, rel=1e-9)
    with pytest.raises(ConfigError, match="from 2 frames"):
        tempo.period_for_length(1, dt)


def test_the_shape_of_a_period_is_the_posterior_mean_of_the_coordinates():
    rng = np.random.default_rng(0)
    a = rng.standard_normal((40, 2))
    ell = np.array([0.2, -0.1])
    periods = np.exp(0.1 + a @ ell)  # log period exactly linear in the coordinates: no residual
    tempo = Tempo.fit(a, periods, np.full(40, 100.0), 1 / 30)
    expected = np.linalg.solve(a.T @ a + RIDGE * np.eye(2), a.T @ (np.log(periods) - np.log(periods).mean()))
    np.testing.assert_allclose(tempo.loading, expected, rtol=1e-12)
    np.testing.assert_allclose(tempo.loading, ell, rtol=0.05)  # the ridge barely pulls with 40 demonstrations
    p = float(np.exp(tempo.log_period + 0.05))
    got = tempo.coordinates(p)
    L = tempo.loading
    np.testing.assert_allclose(got, L * 0.05 / (L @ L + tempo.resid**2), rtol=1e-12)
    far = tempo.coordinates(float(np.exp(tempo.log_period + 3.0)))  # far beyond the demonstrations: capped
    assert np.linalg.norm(far) == pytest.approx(REACH) and far @ L > 0
    np.testing.assert_allclose(tempo.coordinates(tempo.period), 0.0, atol=1e-12)  # the mean period: the mean shape
    # a period drawn for coordinates follows their line, within the residual
    draws = np.log([tempo.draw_period(a[0], np.random.default_rng(k)) for k in range(200)])
    assert abs(draws.mean() - (tempo.log_period + a[0] @ L)) < 4 * tempo.resid / np.sqrt(200) + 1e-9


def test_tempo_round_trips_as_data():
    tempo = Tempo.fit(np.random.default_rng(1).standard_normal((5, 3)), np.array([1.0, 1.1, 0.9, 1.05, 0.95]),
                      np.array([90, 100, 80, 95, 85]), 1 / 30)  # fmt: skip
    arrays, attrs = tempo.state()
    back = Tempo.from_state(arrays, attrs)
    assert back is not None
    np.testing.assert_array_equal(back.loading, tempo.loading)
    assert (back.log_period, back.resid, back.log_cycles, back.log_cycles_std) == (
        tempo.log_period, tempo.resid, tempo.log_cycles, tempo.log_cycles_std)
    assert Tempo.from_state({}, {}) is None
    with pytest.raises(ConfigError, match="positive residual"):
        Tempo.from_state(arrays, {**attrs, "tempo_resid": 0.0})
