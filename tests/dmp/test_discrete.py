"""Discrete DMP: imitation of analytic curves, temporal scaling, goal and start changes."""

from __future__ import annotations

import numpy as np
import pytest

from mocapdmp.core import ConfigError, UnknownNameError
from mocapdmp.dmp import (
    DiscreteDMP,
    canonical_phase,
    derivatives,
    dmp_from_state,
    dmp_state,
    gaussian_basis,
    gaussian_centres,
    gaussian_widths,
    target_force,
)


def minimum_jerk(T=201, duration=1.0, y0=0.0, g=1.0):
    x = np.linspace(0, 1, T)
    return (y0 + (g - y0) * (10 * x**3 - 15 * x**4 + 6 * x**5))[:, None], duration / (T - 1)


def test_basis_and_phase():
    s = canonical_phase(11, 0.1, alpha_s=1.0)
    np.testing.assert_allclose(s, np.exp(-np.arange(11) * 0.1))
    c = gaussian_centres(5, 2.0)
    np.testing.assert_allclose(c, np.exp(-np.linspace(0, 2, 5)))
    np.testing.assert_allclose(gaussian_widths(c, "research"), 5 / c)
    h = gaussian_widths(c, "spacing")
    # neighbours cross at half height
    mid = (c[0] + c[1]) / 2
    assert np.exp(-h[0] * (mid - c[0]) ** 2) == pytest.approx(0.5)
    psi = gaussian_basis(s, c, h)
    np.testing.assert_allclose(psi.sum(axis=1), 1.0)
    with pytest.raises(UnknownNameError, match="spacing"):
        gaussian_widths(c, "wide")


def test_central_differences_exact_for_quadratics():
    t = np.linspace(0, 1, 51)
    y = (3 * t**2 - t + 2)[:, None]
    yd, ydd = derivatives(y, t[1] - t[0])
    np.testing.assert_allclose(yd[:, 0], 6 * t - 1, atol=1e-10)
    np.testing.assert_allclose(ydd[:, 0], 6.0, atol=1e-8)


def test_target_force_of_an_attractor_trajectory_is_zero():
    # a trajectory the unforced system produces needs no force (up to the difference error)
    t = np.arange(400) * 0.005
    w = 5.0
    y = (1 + (0.5 + 2 * t) * np.exp(-w * t))[:, None]
    f = target_force(y, 0.005, alpha=10, beta=2.5, goal=np.array([1.0]))
    assert np.abs(f[2:-2]).max() < 0.01


@pytest.mark.parametrize("fit", ["rollout", "ridge", "lwr"])
def test_imitates_minimum_jerk(fit):
    y, dt = minimum_jerk()
    d = DiscreteDMP(n_bases=30, fit=fit).fit_demos(y, dt)
    out = d.rollout()
    err = np.sqrt(np.mean((out - y) ** 2))
    # stated tolerances, relative to the unit amplitude of the curve
    assert err < {"rollout": 2e-4, "ridge": 2e-3, "lwr": 2e-2}[fit]
    assert out[-1, 0] == pytest.approx(1.0, abs={"rollout": 1e-3, "ridge": 5e-3, "lwr": 5e-2}[fit])


def test_imitates_a_sine_from_a_moving_start():
    t = np.linspace(0, 2, 241)
    y = np.stack([np.sin(2 * np.pi * t), np.cos(3 * t)], axis=1)
    d = DiscreteDMP(n_bases=60).fit_demos(y, t[1] - t[0])
    np.testing.assert_allclose(d.yd0_, [2 * np.pi, 0.0], atol=0.01)
    assert np.sqrt(np.mean((d.rollout() - y) ** 2)) < 5e-3


def test_temporal_scaling():
    y, dt = minimum_jerk(T=101)
    d = DiscreteDMP(n_bases=30).fit_demos(y, dt)
    slow = d.rollout(tau=2.0)
    assert slow.shape[0] == 201
    # twice as slow: every other frame is the original movement
    np.testing.assert_allclose(slow[::2], d.rollout(), atol=2e-3)
    assert d.rollout(n_frames=51).shape == (51, 1)
    with pytest.raises(ConfigError, match="tau must be a positive"):
        d.rollout(tau=-1)


def test_goal_and_start_changes_are_exact_linear_responses():
    y, dt = minimum_jerk(T=201)
    d = DiscreteDMP(n_bases=30).fit_demos(y, dt)
    base = d.rollout()
    moved = d.rollout(goal=d.goal_ + 0.5)
    shift = moved - base
    # the unscaled system is linear: moving the goal adds the attractor's step response
    t = np.arange(201) * dt
    w = 10 / 2
    step = 0.5 * (1 - (1 + w * t) * np.exp(-w * t))
    np.testing.assert_allclose(shift[:, 0], step, atol=1e-10)
    started = d.rollout(y0=d.y0_ + 0.2)
    np.testing.assert_allclose(started[0], d.y0_ + 0.2)


def test_scaled_forcing_follows_the_goal():
    y, dt = minimum_jerk(T=201)
    d = DiscreteDMP(n_bases=30, scaled=True).fit_demos(y, dt)
    assert np.sqrt(np.mean((d.rollout() - y) ** 2)) < 1e-3
    # with the scaled form the whole shape stretches to a new goal
    double = d.rollout(goal=np.array([2.0]))
    np.testing.assert_allclose(double, 2 * y, atol=3e-3)


def test_several_demonstrations_share_weights():
    y1, dt = minimum_jerk(g=1.0)
    y2, _ = minimum_jerk(g=1.2)
    d = DiscreteDMP(n_bases=30).fit_demos(np.stack([y1, y2]), dt)
    assert d.goal_[0] == pytest.approx(1.1)
    mean = (y1 + y2) / 2
    assert np.sqrt(np.mean((d.rollout() - mean) ** 2)) < 5e-3


def test_state_round_trip():
    y, dt = minimum_jerk()
    d = DiscreteDMP(n_bases=12, width="research", fit="ridge").fit_demos(y, dt)
    again = dmp_from_state(*dmp_state(d))
    np.testing.assert_array_equal(again.rollout(tau=1.5), d.rollout(tau=1.5))


def test_real_walk_reproduction(walk_120):
    from mocapdmp.core import joint_channels

    y = walk_120.select(joint_channels(walk_120.values, walk_120.channels)).values
    d = DiscreteDMP(n_bases=40).fit_demos(y, 1 / 120)
    rmse = np.sqrt(np.mean((d.rollout() - y) ** 2, axis=0)).mean()
    # the prototype's 0.8 degrees at 40 bases; this measures about 0.67
    assert rmse < 0.8
