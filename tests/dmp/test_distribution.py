"""The distribution over a rhythmic DMP's parameters: conditioning (closed form) and sampling within a box."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapdmp.dmp import RhythmicDMP
from mocapdmp.dmp.distribution import (
    WeightDistribution, demo_thetas, fit_phase, observed_start, posterior, rollout_design, sample_within, split_theta,
    theta_of,
)  # fmt: skip

TWO_PI = 2.0 * np.pi
DT = 1.0 / 30.0


def toy_dmp(n_bases: int = 4) -> RhythmicDMP:
    """A 2-D rhythmic DMP fitted to three demonstrations at different phases, periods and offsets."""
    demos, phases, periods = [], [0.3, 2.0, 4.1], [1.0, 1.1, 0.95]
    for i, (p, P) in enumerate(zip(phases, periods)):
        phi = p + TWO_PI * np.arange(80) * DT / P
        demos.append(np.stack([5 + i + 10 * np.sin(phi), -2 + 6 * np.cos(phi) + 2 * np.sin(2 * phi)], axis=1))
    return RhythmicDMP(n_bases=n_bases).fit_demos(demos, DT, phases=phases, periods=periods)


def test_distribution_from_fits_spans_the_demonstrations():
    dmp = toy_dmp()
    th = demo_thetas(dmp)
    dist = WeightDistribution.from_fits(th, dmp.demo_periods_, variance=1.0)
    # three demonstrations span two directions; centred on their mean, the covariance is their sample covariance
    assert dist.rank == 2
    np.testing.assert_allclose(dist.cov, np.cov(th.T), atol=1e-9 * np.abs(np.cov(th.T)).max())
    assert dist.period_mean == pytest.approx(np.mean([1.0, 1.1, 0.95]))
    assert dist.period_std == pytest.approx(np.std([1.0, 1.1, 0.95], ddof=1))
    anchor = WeightDistribution.of_dmp(dmp, part="anchor")
    W, g = split_theta(anchor.factor[:, 0], 2)
    assert np.abs(g).max() > 0.1 and np.abs(W).max() < 1e-12 * np.abs(g).max()  # only the anchor varies
    np.testing.assert_array_equal(anchor.mean, theta_of(dmp.weights_, dmp.anchor_))
    arrays, attrs = dist.state()
    again = WeightDistribution.from_state(arrays, attrs)
    np.testing.assert_array_equal(again.factor, dist.factor)
    np.testing.assert_array_equal(again.mean, dist.mean)
    assert WeightDistribution.from_state({}, {}) is None  # a movement stored before distributions were kept


def test_fit_phase_recovers_the_phase_of_frames_on_the_cycle():
    dmp = toy_dmp(n_bases=10)
    pos, vel = dmp.limit_cycle(3600)
    for j in (0, 700, 1900, 3100):
        phase = TWO_PI * j / 3600
        z = dmp.rollout(n_frames=10, y0=pos[j], yd0=vel[j], phase=phase)
        found = fit_phase(dmp, z)
        assert abs(np.degrees(np.angle(np.exp(1j * (found.phase - phase))))) < 1.0  # grid 5 deg, refined twice
        assert found.period == dmp.period_


def test_fit_phase_finds_the_period_of_slower_frames_on_a_log_grid_that_stays_positive():
    dmp = toy_dmp(n_bases=10)
    pos, vel = dmp.limit_cycle(3600)
    slow = 1.2 * dmp.period_
    z = dmp.rollout(n_frames=60, y0=pos[0], yd0=vel[0] / 1.2, phase=0.0, tau=1.2)
    found = fit_phase(dmp, z, fit_period=True, period_std=0.1 * dmp.period_)
    assert found.period == pytest.approx(slow, rel=0.02)
    # a spread wider than a third of the mean (styles of very different pace): a linear grid of
    # +-3 standard deviations would reach periods at and below zero; the log grid never does
    wide = fit_phase(dmp, z, fit_period=True, period_std=0.6 * dmp.period_)
    assert wide.period > 0 and np.isfinite(wide.cost)


def test_posterior_equals_the_closed_form_gaussian_conditional():
    dmp = toy_dmp()
    rng = np.random.default_rng(3)
    P = (dmp.n_bases + 1) * 2
    dist = WeightDistribution(mean=theta_of(dmp.weights_, dmp.anchor_), factor=rng.normal(size=(P, 3)),
                              period_mean=dmp.period_, period_std=0.05)  # fmt: skip
    z = dmp.rollout(n_frames=12, phase=1.2) + rng.normal(scale=0.3, size=(12, 2))
    L = np.array([[2.0, 0.0], [0.5, 1.0]])  # a metric factor G = L L^T
    noise = 0.7
    got = posterior(dmp, dist, z, phase=1.2, period=dmp.period_, metric=L, noise=noise)
    # the textbook form: theta ~ N(m, S), y = A theta + b + e, e ~ N(0, noise I), in the metric's coordinates
    y0, yd0 = observed_start(z, dmp.dt_)
    design = rollout_design(dmp, 12, phase=1.2, period=dmp.period_, y0=y0, yd0=yd0)
    A = np.stack([(design.apply(e) @ L).ravel() for e in np.eye(P)], axis=1)  # (T*K, P)
    y = ((z - design.free) @ L).ravel()
    S = dist.factor @ dist.factor.T
    expected = dist.mean + S @ A.T @ np.linalg.solve(A @ S @ A.T + noise * np.eye(len(y)), y - A @ dist.mean)
    np.testing.assert_allclose(got, expected, rtol=1e-8, atol=1e-8 * np.abs(expected).max())


def box_render(theta: np.ndarray, period: float) -> np.ndarray:
    """A toy rendering: two frames, the parameters and the parameters scaled by the period."""
    return np.stack([theta, theta * period])


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), half_width=st.floats(0.05, 5.0), n=st.integers(0, 12))
def test_samples_never_leave_the_box(seed, half_width, n):
    rng = np.random.default_rng(seed)
    P = 6
    mean = rng.normal(size=P)
    dist = WeightDistribution(mean=mean, factor=rng.normal(size=(P, 3)), period_mean=1.0, period_std=0.1)
    # a box around the mean's rendering (periods are clipped to within 20% of the mean: 0.8-1.2)
    reach = np.abs(mean) * 1.2
    low, high = -reach - half_width, reach + half_width
    draws = sample_within(dist, n, rng, box_render, low, high, tries=3)
    assert draws.thetas.shape == (n, P) and draws.periods.shape == (n,)
    for theta, period in zip(draws.thetas, draws.periods):
        x = box_render(theta, period)
        assert (x >= low).all() and (x <= high).all()
    assert draws.rejected <= 3 * n and draws.shrunk <= n
