"""The latent-space constraints' objective and its balance term: exact cases, gradients against central
differences."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mocapdmp.core.com import GRAVITY
from mocapdmp.core.fk import Kinematics
from mocapdmp.core.measures import Baseline
from mocapdmp.core.nnls import friction_pyramid, nonnegative_least_squares
from mocapdmp.models import TrainConfig
from mocapdmp.models.balance import Balance, acceleration_kernel
from mocapdmp.models.constraints import (
    CLEARANCE, ConstraintWeights, Scene, build_problem, closeness, modelled_channels, other_channels,
)
from mocapdmp.models.generation import generate
from mocapdmp.models.pipeline import Travel
from mocapdmp.services import train

WALKS, RUNS = (1, 2), (17, 19)


@pytest.fixture(scope="module")
def walk(cmu35_30fps):
    return cmu35_30fps[2]


@pytest.fixture(scope="module")
def baseline(walk):
    return Baseline.from_motions([walk])


@pytest.fixture(scope="module")
def balance(walk, baseline):
    b = baseline
    return Balance.of(walk.skeleton, b.points, up=b.up, horizontal=b.horizontal, floor=b.floor,
                      metres_per_unit=b.metres_per_unit, fps=walk.fps)  # fmt: skip


@pytest.fixture(scope="module")
def model(cmu35_30fps):
    """Per-joint DMPs (no network: fast); the objective is the same for every kind."""
    return train([cmu35_30fps[n] for n in WALKS + RUNS], TrainConfig(model="dmp", n_bases=15, dmp_type="discrete"))


def positions(balance, motion):
    kin = Kinematics(motion.skeleton, points=balance.names)
    return kin.positions(kin.values_of(motion))


@pytest.mark.parametrize("fps, spacing, taps", [(30.0, 1, 7), (120.0, 4, 27), (60.0, 2, 13)])
def test_the_acceleration_kernel_is_exact_for_a_quadratic_path(fps, spacing, taps):
    k = acceleration_kernel(fps, spacing=spacing)
    assert len(k) == taps
    t = (np.arange(len(k)) - len(k) // 2) / fps
    assert np.sum(k * (1.5 * t**2 - 2.0 * t + 0.3)) == pytest.approx(3.0, rel=1e-9)  # x'' = 2 * 1.5
    assert abs(np.sum(k)) < 1e-9


def toy(fps=30.0):
    """Four foot points at the corners of a 20 cm square on the floor (Z up, metres), one 70 kg mass between two
    points."""
    return Balance(
        names=("p0", "p1", "p2", "p3", "a", "b"), feet=4, up=2, horizontal=(0, 1), floor=0.0, metres_per_unit=1.0,
        fps=fps, starts=np.array([4]), ends=np.array([5]), fraction=np.array([0.5]), mass=np.array([70.0]), height=1.7,
    )  # fmt: skip


def toy_positions(T, mass_at):
    X = np.zeros((T, 6, 3))
    X[:, :4, :2] = [[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]
    X[:, 4] = np.asarray(mass_at) - [0, 0, 0.2]
    X[:, 5] = np.asarray(mass_at) + [0, 0, 0.2]
    return X


def test_a_body_in_free_fall_needs_nothing_of_the_floor():
    """The mass falls with g: its momentum changes by gravity alone (residual 0 with no foot planted)."""
    b = toy()
    X = toy_positions(20, [0.0, 0.0, 1.0])
    t = np.arange(20) / b.fps
    X[:, 4:, 2] -= (0.5 * GRAVITY * t**2)[:, None]
    bv = b.evaluate(X, np.zeros((20, 4), dtype=bool))
    value, r = bv.value, bv.residual
    assert r.shape == (14, 6)  # 3 frames at each end have no full window
    assert value < 1e-18 and np.abs(r).max() < 1e-9


def test_a_body_held_still_is_carried_by_its_planted_feet_and_by_nothing_else():
    """Standing still the body needs one body weight up: feet around its centre of mass give it, no feet give
    nothing (all of it residual), feet beside it cannot give it without a turning moment."""
    b = toy()
    planted = np.ones((12, 4), dtype=bool)
    over = b.evaluate(toy_positions(12, [0.05, -0.02, 1.0]), planted).residual
    assert np.abs(over).max() < 1e-4  # the ridge's share
    none = b.evaluate(toy_positions(12, [0.05, -0.02, 1.0]), ~planted).residual
    np.testing.assert_allclose(none[:, :3], np.tile([0.0, 0.0, 1.0], (6, 1)), atol=1e-12)  # m (a - g): m g, up
    np.testing.assert_allclose(none[:, 3:], 0.0, atol=1e-12)
    beside = b.evaluate(toy_positions(12, [0.5, 0.0, 1.0]), planted).residual
    assert np.linalg.norm(beside, axis=1).min() > 0.05


def test_the_balance_residual_agrees_with_the_measurement_on_a_captured_walk(walk, balance, baseline):
    """A captured walk: its feet as the measurement finds them, a residual as small as MuJoCo's (0.011 BW, docs)."""
    X = positions(balance, walk)
    h = (X[:, : balance.feet, baseline.up] - baseline.floor) * baseline.metres_per_unit
    planted = h - np.asarray(baseline.rest)[None] < 0.04
    r = balance.evaluate(X, planted).residual
    assert np.linalg.norm(r[:, :3], axis=1).mean() < 0.02


def test_the_balance_gradient_matches_central_differences(walk, balance, baseline):
    X = positions(balance, walk)[:30]
    h = (X[:, : balance.feet, baseline.up] - baseline.floor) * baseline.metres_per_unit
    planted = h - np.asarray(baseline.rest)[None] < 0.04
    planted[12:15] = False  # a flight: the whole wrench is residual there
    G = balance.evaluate(X, planted).grad  # the floor's forces solved for: the envelope theorem's gradient
    rng = np.random.default_rng(3)
    eps = 1e-6 / balance.metres_per_unit  # a micrometre
    for _ in range(40):
        t, i, k = rng.integers(0, 30), rng.integers(0, len(balance.names)), rng.integers(0, 3)
        up, down = X.copy(), X.copy()
        up[t, i, k] += eps
        down[t, i, k] -= eps
        fd = (balance.evaluate(up, planted).value - balance.evaluate(down, planted).value) / (2 * eps)
        assert G[t, i, k] == pytest.approx(fd, rel=1e-4, abs=1e-9 * max(1.0, np.abs(G).max()))


def test_with_the_floor_forces_given_both_gradients_match_central_differences(walk, balance, baseline):
    X = positions(balance, walk)[:30]
    h = (X[:, : balance.feet, baseline.up] - baseline.floor) * baseline.metres_per_unit
    planted = h - np.asarray(baseline.rest)[None] < 0.04
    rng = np.random.default_rng(4)
    lam = np.abs(rng.normal(scale=0.05, size=balance.unknowns(30)))
    bv = balance.evaluate(X, planted, lam)
    eps = 1e-6 / balance.metres_per_unit
    for _ in range(20):
        t, i, k = rng.integers(0, 30), rng.integers(0, len(balance.names)), rng.integers(0, 3)
        up, down = X.copy(), X.copy()
        up[t, i, k] += eps
        down[t, i, k] -= eps
        fd = (balance.evaluate(up, planted, lam).value - balance.evaluate(down, planted, lam).value) / (2 * eps)
        assert bv.grad[t, i, k] == pytest.approx(fd, rel=1e-4, abs=1e-9 * max(1.0, np.abs(bv.grad).max()))
    for _ in range(20):
        t, j = rng.integers(0, lam.shape[0]), rng.integers(0, lam.shape[1])
        up, down = lam.copy(), lam.copy()
        up[t, j] += 1e-6
        down[t, j] -= 1e-6
        fd = (balance.evaluate(X, planted, up).value - balance.evaluate(X, planted, down).value) / 2e-6
        assert bv.lam_grad[t, j] == pytest.approx(fd, rel=1e-4, abs=1e-9 * max(1.0, np.abs(bv.lam_grad).max()))


def test_the_solved_floor_forces_minimise_the_term(walk, balance, baseline):
    """The term with the forces solved for is the least over forces: any other non-negative forces give more."""
    X = positions(balance, walk)[:30]
    h = (X[:, : balance.feet, baseline.up] - baseline.floor) * baseline.metres_per_unit
    planted = h - np.asarray(baseline.rest)[None] < 0.04
    best = balance.evaluate(X, planted)
    rng = np.random.default_rng(5)
    for _ in range(5):
        other = np.maximum(best.lam + rng.normal(scale=1e-3, size=best.lam.shape), 0.0)
        assert balance.evaluate(X, planted, other).value >= best.value - 1e-15


def test_at_120_fps_every_fourth_frame_is_judged_and_the_gradient_still_matches_central_differences():
    b = toy(fps=120.0)
    T = 60
    X = toy_positions(T, [0.05, 0.0, 1.0])
    rng = np.random.default_rng(6)
    X[:, 4:] += np.cumsum(rng.normal(scale=2e-3, size=(T, 2, 3)), axis=0)  # a wandering body
    planted = rng.random((T, 4)) < 0.6
    assert list(b.judged(T)) == list(range(13, 47, 4))  # a 27-tap kernel: 30 fps's seven, 4 frames apart
    bv = b.evaluate(X, planted)
    assert bv.residual.shape == (9, 6)
    for _ in range(30):
        t, i, k = rng.integers(0, T), rng.integers(0, 6), rng.integers(0, 3)
        up, down = X.copy(), X.copy()
        up[t, i, k] += 1e-7
        down[t, i, k] -= 1e-7
        fd = (b.evaluate(up, planted).value - b.evaluate(down, planted).value) / 2e-7
        assert bv.grad[t, i, k] == pytest.approx(fd, rel=1e-4, abs=1e-9 * max(1.0, np.abs(bv.grad).max()))


def test_the_floor_solver_reaches_the_same_optimum_from_a_warm_start():
    rng = np.random.default_rng(0)
    A = np.abs(rng.normal(size=(50, 6, 24)))
    b = rng.normal(size=(50, 6))
    x = nonnegative_least_squares(A, b, 1e-6)
    warm = nonnegative_least_squares(A, b, 1e-6, start=b - np.einsum("fkn,fn->fk", A, x) + 0.01)
    np.testing.assert_allclose(warm, x, atol=1e-8)


def test_the_friction_pyramid_lies_on_the_cone_about_any_up_axis():
    e = friction_pyramid(0.8, 8, up=1, horizontal=(0, 2))
    np.testing.assert_allclose(e[:, 1], 1.0)
    np.testing.assert_allclose(np.hypot(e[:, 0], e[:, 2]), 0.8)


def _scene(model, frames=24):
    draft = generate(model, "walk", frames=frames, steps=[Travel()])
    motion = draft.motion
    mcols = [model.channels.index(c) for c in modelled_channels(model)]
    return Scene(
        z0=draft.z, start=model.decode(draft.z)[:, mcols], contacts=draft.contacts, fps=motion.fps,
        others=motion.values[:, [motion.channels.index(c) for c in other_channels(model)]], travels=True,
    )  # fmt: skip


@pytest.mark.parametrize("fps", [30.0, 120.0])
def test_the_objective_gradient_with_balance_matches_central_differences(model, fps):
    """Every term at once (data, floor, rest, slide, skim, limits, steps, smoothness, root, residual, balance), at the
    model's rate and at one where the per-frame scales and the balance's spacing change."""
    scene = dataclasses.replace(_scene(model, frames=24 if fps == 30.0 else 40), fps=fps)
    weights = dataclasses.replace(ConstraintWeights(), balance=100.0)
    problem = build_problem(model, scene, model.grounding.baseline, weights)
    rng = np.random.default_rng(1)
    theta = problem.x0 + 1e-3 * rng.normal(size=problem.x0.shape)
    _, g = problem.objective(theta)
    for j in rng.choice(theta.size, 30, replace=False):
        e = np.zeros_like(theta)
        e[j] = 1e-6
        fd = (problem.objective(theta + e)[0] - problem.objective(theta - e)[0]) / 2e-6
        assert g[j] == pytest.approx(fd, rel=1e-3, abs=1e-7 * max(1.0, np.abs(g).max()))


def test_the_balance_term_lowers_what_the_floor_cannot_give(model):
    """Solved with the balance term, the body needs less of the floor than its feet can give than solved without."""
    scene = _scene(model, frames=60)
    base = model.grounding.baseline
    b = Balance.of(model.skeleton, base.points, up=base.up, horizontal=base.horizontal, floor=base.floor,
                   metres_per_unit=base.metres_per_unit, fps=scene.fps)  # fmt: skip
    from mocapdmp.models.constraints import planted, solve, with_channels

    draft = generate(model, "walk", frames=60, steps=[Travel()])
    held = planted(draft.contacts) > 0
    out = []
    for weight in (0.0, 100.0):
        X, d = solve(model, scene, base, dataclasses.replace(ConstraintWeights(), balance=weight))
        motion = draft.motion.replace(values=with_channels(model, draft.motion, X, d))
        out.append(b.evaluate(positions(b, motion), held).value)
    assert out[1] < 0.5 * out[0]


def test_the_skimming_ramp_is_continuously_differentiable_through_the_floor_and_the_clearance():
    """1 on and below the floor, 0 from CLEARANCE up, its derivative that of central differences everywhere and 0 at
    both ends (a kink there let L-BFGS park swinging feet at the clearance and stop)."""
    h = np.concatenate([np.linspace(-0.02, 0.06, 401), [0.0, CLEARANCE]])
    n, dn = closeness(h)
    assert np.all(n[h <= 0] == 1.0) and np.all(n[h >= CLEARANCE] == 0.0)
    assert np.all(np.diff(n[:401]) <= 0)
    eps = 1e-7
    fd = (closeness(h + eps)[0] - closeness(h - eps)[0]) / (2 * eps)
    np.testing.assert_allclose(dn, fd, atol=1e-5 / CLEARANCE)
    for edge in (0.0, CLEARANCE):  # one-sided slopes agree: both 0
        left = (closeness(edge)[0] - closeness(edge - 1e-6)[0]) / 1e-6
        right = (closeness(edge + 1e-6)[0] - closeness(edge)[0]) / 1e-6
        assert abs(left) < 1e-3 / CLEARANCE and abs(right) < 1e-3 / CLEARANCE


def test_the_solver_moves_each_unknown_in_units_of_its_typical_size(model):
    """The latent path in its spread, the root in ROOT_SCALE metres, the residual in RESIDUAL_SCALE training spreads."""
    from mocapdmp.models.constraints import RESIDUAL_SCALE, ROOT_SCALE

    scene = _scene(model, frames=24)
    base = model.grounding.baseline
    problem = build_problem(model, scene, base)
    T, K = scene.z0.shape
    mcols = [model.channels.index(c) for c in modelled_channels(model)]
    z, d, e = np.split(problem.scale, [T * K, T * K + 3 * T])
    np.testing.assert_allclose(z, np.sqrt(np.var(scene.z0) + 1e-9))
    np.testing.assert_allclose(d * base.metres_per_unit, ROOT_SCALE)
    spread = RESIDUAL_SCALE * model.normaliser[1][mcols]
    np.testing.assert_allclose(e.reshape(T, -1), np.broadcast_to(spread, (T, len(mcols))))


def test_a_bvh_models_largest_steps_leave_the_boundaries_between_demonstrations_out():
    """Two demonstrations end to end, a large jump where they meet: the bound is the largest real step (plus the
    slack), never the jump, and never above the largest real step."""
    from types import SimpleNamespace

    from mocapdmp.models.constraints import STEP_SLACK, _max_steps

    rng = np.random.default_rng(3)
    a = np.cumsum(rng.uniform(-1.0, 1.0, size=(50, 3)), axis=0)
    b = 90.0 + np.cumsum(rng.uniform(-2.0, 2.0, size=(40, 3)), axis=0)  # starts 90 degrees away
    frames = np.concatenate([a, b])
    movements = {"walk": SimpleNamespace(names=("a",)), "run": SimpleNamespace(names=("b",))}
    model = SimpleNamespace(
        channels=("J.vx", "J.vy", "J.vz"), coding=object(), training_frames=frames, fps=30.0,
        labels=("walk", "run"), movement=movements.__getitem__,
        skeleton=SimpleNamespace(units=SimpleNamespace(angle="deg")),
    )  # fmt: skip
    bound = _max_steps(model, None, 30.0) - STEP_SLACK
    real = np.maximum(np.abs(np.diff(a, axis=0)).max(axis=0), np.abs(np.diff(b, axis=0)).max(axis=0))
    assert np.all(bound <= real + 1e-12)
    np.testing.assert_allclose(bound, np.sort(np.abs(np.diff(frames, axis=0)), axis=0)[-2])  # one boundary left out
    assert np.all(bound < 30.0)  # the jump is about 90
    # at 60 fps the same motion moves half as far per frame
    np.testing.assert_allclose(_max_steps(model, None, 60.0) - STEP_SLACK, bound / 2)
