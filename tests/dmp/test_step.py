"""The DMP step API: one frame at a time equals the batch rollout, and a moving goal and tempo match the ODE."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mocapdmp.core.errors import ConfigError
from mocapdmp.dmp import DiscreteDMP, RhythmicDMP, rollout_loop, transition
from mocapdmp.dmp.step import Stepper, step_transition

DT = 1 / 30


def discrete_dmp(scaled: bool = False) -> DiscreteDMP:
    t = np.linspace(0.0, 1.5, 46)
    y = np.stack([np.sin(2 * t) + t, np.cos(3 * t) - 0.5 * t**2, 0.3 * t], axis=1)
    return DiscreteDMP(n_bases=15, scaled=scaled).fit_demos(y, DT)


def rhythmic_dmp() -> RhythmicDMP:
    t = np.arange(90) * DT
    w = 2 * np.pi / 1.1
    y = np.stack([10 * np.sin(w * t) + 3, 4 * np.cos(2 * w * t) - 5 * np.sin(w * t + 0.3)], axis=1)
    return RhythmicDMP(n_bases=12, period=1.1).fit_demos(y, DT)


@pytest.mark.parametrize("beta", [2.5, 1.0, 6.0])  # critical (alpha / 4), over- and underdamped
@pytest.mark.parametrize("tau", [0.05, 0.175, 1.0, 3.0])
@pytest.mark.parametrize("dt", [1 / 240, 1 / 30, 0.2])
def test_closed_form_step_equals_the_matrix_exponential(beta, tau, dt):
    closed, exact = step_transition(10.0, beta, tau, dt), transition(10.0, beta, tau, dt)
    for name in ("A", "b0", "b1"):
        np.testing.assert_allclose(getattr(closed, name), getattr(exact, name), rtol=1e-10, atol=1e-13, err_msg=name)


@pytest.mark.parametrize("scaled", [False, True])
@pytest.mark.parametrize("tau", [1.0, 1.7])
def test_discrete_steps_equal_the_batch_rollout(scaled, tau):
    dmp = discrete_dmp(scaled)
    batch = dmp.rollout(tau=tau, dt=1 / 50)
    stepper = Stepper.start(dmp, tau=tau, dt=1 / 50)
    steps = np.vstack([stepper.y[None], stepper.run(batch.shape[0] - 1)])
    np.testing.assert_allclose(steps, batch, rtol=1e-10, atol=1e-10)
    assert stepper.phase == pytest.approx(np.exp(-dmp.alpha_s * (batch.shape[0] - 1) / 50 / tau), rel=1e-12)


@pytest.mark.parametrize("tau", [1.0, 0.8])
def test_rhythmic_steps_equal_the_batch_rollout_from_any_phase(tau):
    dmp = rhythmic_dmp()
    y0, yd0 = np.array([2.0, -1.0]), np.array([30.0, 5.0])
    batch = dmp.rollout(n_frames=200, tau=tau, y0=y0, yd0=yd0, phase=1.3)
    stepper = Stepper.start(dmp, y0=y0, yd0=yd0, tau=tau, phase=1.3)
    steps = np.vstack([stepper.y[None], stepper.run(199)])
    np.testing.assert_allclose(steps, batch, rtol=1e-10, atol=1e-10)


def test_a_goal_moved_mid_movement_equals_the_rollout_with_that_goal_per_frame():
    dmp = rhythmic_dmp()
    new = dmp.anchor_ + np.array([8.0, -3.0])
    stepper = Stepper.start(dmp)
    out = [stepper.y.copy()]
    phases = [stepper.phase]
    for k in range(1, 150):
        out.append(stepper.step(goal=new if k == 60 else None).copy())
        phases.append(stepper.phase)
    goal = np.where(np.arange(150)[:, None] >= 60, new, dmp.anchor_)  # the new goal holds from frame 60 on
    force = dmp.forcing(np.array(phases))
    ref = rollout_loop(dmp.y0_, dmp.yd0_, goal, force, dt=DT, alpha=dmp.alpha, beta=dmp.beta_, tau=dmp.tau_)
    np.testing.assert_allclose(np.array(out), ref, rtol=1e-10, atol=1e-10)
    # and the movement settles around the new anchor: its mean over the last cycle moves by the change
    before = dmp.rollout(n_frames=150)
    shift = np.array(out)[-33:].mean(axis=0) - before[-33:].mean(axis=0)
    np.testing.assert_allclose(shift, new - dmp.anchor_, atol=0.3)


def _ode_reference(dmp, y0, yd0, goals, taus, dt):  # type: ignore[no-untyped-def]
    """The ODE integrated by scipy over each step: the input linear between frames, tau constant within a step."""
    rhythmic = isinstance(dmp, RhythmicDMP)
    C = y0.size
    phase = 0.0 if rhythmic else 1.0
    phases = [phase]
    for tau in taus:
        phase = phase + dt / (tau * dmp.tau_) if rhythmic else phase * np.exp(-dmp.alpha_s * dt / tau)
        phases.append(phase)
    f = dmp.forcing(np.array(phases)) if rhythmic else dmp.forcing(np.array(phases), goal=goals[0], y0=y0)
    v = dmp.alpha * dmp.beta_ * goals + f
    x = np.concatenate([y0, yd0])
    out = [y0.copy()]
    for k, tau in enumerate(taus):
        T = tau * dmp.tau_ if rhythmic else tau

        def rhs(t, s, k=k, T=T):  # type: ignore[no-untyped-def]
            u = v[k] + (v[k + 1] - v[k]) * t / dt
            y, yd = s[:C], s[C:]
            return np.concatenate([yd, (u - dmp.alpha * dmp.beta_ * y - dmp.alpha * T * yd) / T**2])

        x = solve_ivp(rhs, (0.0, dt), x, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
        out.append(x[:C].copy())
    return np.array(out)


@pytest.mark.parametrize("kind", ["discrete", "rhythmic"])
def test_a_moving_goal_and_a_changing_tempo_match_the_ode(kind):
    dmp = discrete_dmp() if kind == "discrete" else rhythmic_dmp()
    n = 80
    base = dmp.goal_ if kind == "discrete" else dmp.anchor_
    goals = base + np.outer(np.sin(np.arange(n + 1) / 9.0), np.arange(1, base.size + 1))  # a goal moving every frame
    taus = np.where(np.arange(n) < 30, 1.0, np.where(np.arange(n) < 55, 1.6, 0.7))  # slower, then faster
    y0, yd0 = dmp.y0_ + 0.5, dmp.yd0_
    stepper = Stepper.start(dmp, y0=y0, yd0=yd0, goal=goals[0])
    out = [stepper.y.copy()] + [stepper.step(goal=goals[k + 1], tau=taus[k]).copy() for k in range(n)]
    ref = _ode_reference(dmp, y0, yd0, goals, taus, DT)
    scale = np.abs(ref).max()
    np.testing.assert_allclose(np.array(out), ref, rtol=0, atol=1e-9 * scale)


def test_tempo_changes_the_pace_of_the_phase():
    dmp = rhythmic_dmp()
    stepper = Stepper.start(dmp)
    stepper.run(10)
    stepper.run(10, tau=2.0)  # twice as slow: half the phase per frame
    assert stepper.phase == pytest.approx(10 * DT / dmp.tau_ + 10 * DT / (2 * dmp.tau_), rel=1e-12)


def test_bad_settings_are_refused():
    dmp = rhythmic_dmp()
    with pytest.raises(ConfigError, match="tau must be a positive number"):
        Stepper.start(dmp).step(tau=0.0)
    with pytest.raises(ConfigError, match="goal must have shape"):
        Stepper.start(dmp).step(goal=np.zeros(5))
    with pytest.raises(ConfigError, match="not fitted"):
        Stepper.start(RhythmicDMP())
