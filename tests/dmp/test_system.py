"""The transformation system against exact solutions."""

from __future__ import annotations

import numpy as np
import pytest

from mocapdmp.dmp import rollout_loop, rollout_matrix, rollout_operator, transition

ALPHA, BETA = 10.0, 2.5


def critically_damped(t, y0, yd0, g, tau=1.0):
    """Exact solution of tau^2 ydd = alpha (beta (g - y) - tau yd) with beta = alpha / 4."""
    w = ALPHA / (2 * tau)
    e0 = y0 - g
    return g + (e0 + (yd0 + w * e0) * t) * np.exp(-w * t)


@pytest.mark.parametrize("tau", [0.5, 1.0, 3.0])
def test_zero_forcing_matches_exact_solution_and_reaches_goal(tau):
    dt, T = 0.01, 1500
    t = np.arange(T) * dt
    y0, yd0, g = np.array([1.0, -2.0]), np.array([3.0, 0.5]), np.array([-1.0, 4.0])
    y = rollout_matrix(y0, yd0, g, np.zeros((T, 2)), dt=dt, alpha=ALPHA, beta=BETA, tau=tau)
    exact = critically_damped(t[:, None], y0, yd0, g, tau)
    # the discretisation is exact: only rounding error remains
    np.testing.assert_allclose(y, exact, atol=1e-10)
    np.testing.assert_allclose(y[-1], g, atol=1e-6 if tau <= 1 else 1e-2)


def test_constant_force_shifts_equilibrium():
    T = 3000
    f = np.full((T, 1), 5.0)
    y = rollout_matrix(np.zeros(1), np.zeros(1), np.ones(1), f, dt=0.01, alpha=ALPHA, beta=BETA)
    assert y[-1, 0] == pytest.approx(1.0 + 5.0 / (ALPHA * BETA), abs=1e-9)


def test_linear_force_is_integrated_exactly():
    # first-order hold: a force linear in time is represented exactly, so any dt gives the same samples
    T_fine, k = 401, 4
    t = np.arange(T_fine) * 0.0025
    f = (3.0 - 20.0 * t)[:, None]
    fine = rollout_matrix(np.zeros(1), np.ones(1), np.zeros(1), f, dt=0.0025, alpha=ALPHA, beta=BETA)
    coarse = rollout_matrix(np.zeros(1), np.ones(1), np.zeros(1), f[::k], dt=0.01, alpha=ALPHA, beta=BETA)
    np.testing.assert_allclose(coarse, fine[::k], atol=1e-12)


@pytest.mark.parametrize("T", [1, 2, 3, 120])
def test_matrix_rollout_equals_step_loop(T):
    rng = np.random.default_rng(0)
    f = rng.normal(size=(4, 3, T, 5)) * 50
    y0, yd0 = rng.normal(size=(4, 3, 5)), rng.normal(size=(4, 3, 5))
    g = rng.normal(size=(4, 3, T, 5))  # a goal that moves every frame
    kw = dict(dt=1 / 120, alpha=ALPHA, beta=BETA, tau=1.3, velocity=True)
    ym, vm = rollout_matrix(y0, yd0, g, f, **kw)
    yl, vl = rollout_loop(y0, yd0, g, f, **kw)
    np.testing.assert_allclose(ym, yl, rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(vm, vl, rtol=1e-12, atol=1e-9)
    assert np.array_equal(ym[..., 0, :], y0)


def test_operator_structure():
    op = rollout_operator(50, 0.02, ALPHA, BETA, 1.0)
    assert np.all(op.R[0] == 0) and np.allclose(np.triu(op.R, 1), 0)
    assert np.allclose(op.P[0], [1, 0]) and np.allclose(op.Pd[0], [0, 1])
    tr = transition(ALPHA, BETA, 1.0, 0.02)
    assert np.all(np.abs(np.linalg.eigvals(tr.A)) < 1)
