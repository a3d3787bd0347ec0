"""Inverse dynamics against exact answers: a pendulum's torque, a body in free fall, a body standing still."""

from __future__ import annotations

import mujoco  # a dependency of mocapdmp (pyproject.toml): never skipped
import numpy as np
import pytest

from mocapdmp.core import Motion
from mocapdmp.core.com import GRAVITY
from mocapdmp.core.contacts import learn_ground
from mocapdmp.dynamics.inverse import (
    analyse,
    generalised_forces,
    prepare_body,
    trajectory,
)
from mocapdmp.core.nnls import nonnegative_least_squares
from mocapdmp.io import read_bvh

from ..helpers import DATA

PENDULUM = """<mujoco>
  <option gravity="0 0 -9.81"/>
  <worldbody>
    <body name="arm" pos="0 0 2">
      <joint name="swing" type="hinge" axis="1 0 0"/>
      <inertial pos="0 0 -0.8" mass="3" diaginertia="0.05 0.04 0.01"/>
    </body>
  </worldbody>
</mujoco>"""


def _pendulum_torque(theta, acc):
    """The torque a motor at the pivot needs: (I_cm + m L^2) theta'' + m g L sin(theta) (the bob hangs at -z)."""
    m, L, I = 3.0, 0.8, 0.05
    return (I + m * L * L) * acc + m * GRAVITY * L * np.sin(theta)


def test_a_pendulums_torque_is_its_closed_form():
    model = mujoco.MjModel.from_xml_string(PENDULUM)
    data = mujoco.MjData(model)
    fps, w, A = 240.0, 2 * np.pi * 0.8, 1.1
    t = np.arange(240) / fps
    theta = A * np.sin(w * t)
    vel, acc = A * w * np.cos(w * t), -A * w * w * np.sin(w * t)
    exact = generalised_forces(model, data, theta[:, None], vel[:, None], acc[:, None])[:, 0]
    np.testing.assert_allclose(exact, _pendulum_torque(theta, acc), rtol=1e-12, atol=1e-12)
    # from the angles alone: the 5-frame average and central differences, within 0.1% of the torque's range
    qs, qv, qa, valid = trajectory(model, theta[:, None], fps)
    assert valid.sum() == 240 - 6
    est = generalised_forces(model, data, qs, qv, qa)[valid, 0]
    span = np.ptp(_pendulum_torque(theta, acc))
    assert np.abs(est - _pendulum_torque(theta, acc)[valid]).max() < 1e-3 * span


@pytest.fixture(scope="module")
def mixamo():
    """The Mixamo-named test skeleton standing in its rest pose (upright, feet flat), its floor learned from it."""
    sk = read_bvh(DATA / "mixamo.bvh").skeleton
    values = np.zeros((24, len(sk.channels)))
    values[:, sk.channels.index("mixamorig:Hips.ty")] = 100.0
    standing = Motion(values=values, channels=sk.channels, fps=30.0, skeleton=sk, name="standing")
    return standing, learn_ground([standing])


def test_a_body_standing_still_is_held_up_by_the_floor_with_no_residual(mixamo):
    standing, ground = mixamo
    d = analyse(standing, ground)
    s = d.summary()
    assert s.frames == 24 - 6 and s.contact_fraction == 1.0
    # the floor carries one body weight, straight up, and nothing is left at the root
    np.testing.assert_allclose(d.grf[d.valid] / d.weight, [[0.0, 0.0, 1.0]] * s.frames, atol=1e-4)
    assert s.residual_mean_bw < 1e-4 and s.residual_torque_mean_bwh < 1e-4
    assert s.com_residual_mean_bw == 0.0


def test_a_body_in_free_fall_needs_nothing_in_flight(cmu35_skeleton):
    sk = cmu35_skeleton
    mpu = sk.metres_per_unit
    standing = Motion(values=np.zeros((10, len(sk.channels))), channels=sk.channels, fps=30.0, skeleton=sk, name="standing")
    ground = learn_ground([standing])
    t = np.arange(20) / 30.0
    values = np.zeros((20, len(sk.channels)))
    values[:, sk.channels.index("root.TY")] = (3.0 - 0.5 * GRAVITY * t**2) / mpu
    values[:, sk.channels.index("root.TX")] = 0.8 * t / mpu
    values[:, sk.channels.index("lfemur.rx")] = -30.0  # a pose, held
    fall = Motion(values=values, channels=sk.channels, fps=30.0, skeleton=sk, name="fall")
    d = analyse(fall, ground)
    assert not d.contacts.any() and d.valid.sum() == 14
    assert np.abs(d.residual_bw[d.valid]).max() < 1e-9
    assert np.abs(d.residual_torque_bwh[d.valid]).max() < 1e-9
    assert np.abs(d.joint_torque[d.valid]).max() < 1e-6  # nothing holds the leg up in free fall
    # held in the air without falling, one body weight is missing
    held = fall.replace(values=np.where(np.array(sk.channels) == "root.TY", 3.0 / mpu, values))
    h = analyse(held, ground).summary()
    assert h.residual_mean_bw == pytest.approx(1.0, abs=1e-9)


def test_the_contact_solver_is_the_nonnegative_least_squares_optimum():
    from scipy.optimize import nnls

    rng = np.random.default_rng(7)
    A = rng.normal(size=(40, 6, 64)) * (rng.random((40, 1, 64)) < 0.6)
    b = rng.normal(size=(40, 6))
    x = nonnegative_least_squares(A, b, 1e-6)
    assert (x >= 0).all()
    for f in range(40):
        ref, _ = nnls(np.vstack([A[f], 1e-3 * np.eye(64)]), np.concatenate([b[f], np.zeros(64)]), maxiter=10_000)

        def objective(v, f=f):
            return float(np.sum((A[f] @ v - b[f]) ** 2) + 1e-6 * np.sum(v**2))

        assert objective(x[f]) <= objective(ref) + 1e-12


def test_a_body_is_built_once_per_skeleton_and_reused(mixamo):
    standing, ground = mixamo
    body = prepare_body(standing.skeleton, ground, mass=55.0)
    a = analyse(standing, ground, body=body)
    assert a.mass == 55.0 and a.summary().residual_mean_bw < 1e-4
    assert mujoco.mj_getTotalmass(body.model) == pytest.approx(55.0, rel=1e-6)
