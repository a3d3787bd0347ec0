"""Forward kinematics of ASF/AMC against hand-computed poses."""

from __future__ import annotations

import numpy as np
import pytest

from mocapdmp.core import Motion
from mocapdmp.core.kinematics import euler_matrix, forward_kinematics
from mocapdmp.core.skeleton import Bone, Root, Units
from mocapdmp.io.asf import make_skeleton


def chain(axis=(0.0, 0.0, 0.0)):
    bones = (
        Bone(id=1, name="a", direction=(0.0, 1.0, 0.0), length=2.0, axis=axis, dof=("rx", "ry", "rz")),
        Bone(id=2, name="b", direction=(0.0, 1.0, 0.0), length=1.0, axis=axis, dof=("rx",)),
    )
    return make_skeleton(name="chain", units=Units(), root=Root(), bones=bones, hierarchy=(("root", ("a",)), ("a", ("b",))))


def motion(sk, **values):
    v = np.zeros((1, len(sk.channels)))
    for k, x in values.items():
        v[0, sk.channels.index(k.replace("__", "."))] = x
    return Motion(values=v, channels=sk.channels, fps=30, skeleton=sk, name="m")


def test_rest_pose_is_the_sum_of_bone_vectors():
    sk = chain()
    pose = forward_kinematics(motion(sk, root__TX=1.0))
    assert pose.names == ("root", "a", "b")
    np.testing.assert_allclose(pose.positions[0], [[1, 0, 0], [1, 2, 0], [1, 3, 0]])


def test_rotations_compose_down_the_chain():
    sk = chain()
    # a turns 90 degrees about z: y becomes -x; b turns 90 more about x, but b lies along -x now: no effect
    pose = forward_kinematics(motion(sk, a__rz=90.0))
    np.testing.assert_allclose(pose.positions[0, 2], [-3, 0, 0], atol=1e-12)
    pose = forward_kinematics(motion(sk, b__rx=90.0))
    # b about x: its y direction goes to z
    np.testing.assert_allclose(pose.positions[0, 2], [0, 2, 1], atol=1e-12)
    pose = forward_kinematics(motion(sk, root__RX=90.0))
    np.testing.assert_allclose(pose.positions[0, 2], [0, 0, 3], atol=1e-12)


def test_bone_axis_changes_the_rotation_frame():
    # with axis (0, 0, 90) the bone's local x is world y: rx then turns about world y
    sk = chain(axis=(0.0, 0.0, 90.0))
    pose = forward_kinematics(motion(sk, a__rx=90.0))
    np.testing.assert_allclose(pose.positions[0, 1], [0, 2, 0], atol=1e-12)  # a lies along y: unchanged
    C = euler_matrix(np.array([0.0, 0.0, 90.0]), "XYZ")
    np.testing.assert_allclose(C @ [1, 0, 0], [0, 1, 0], atol=1e-12)


def test_cmu_bone_lengths_are_kept(walk_120):
    pose = forward_kinematics(walk_120.frames(0, 50))
    sk = walk_120.skeleton
    for i, name in enumerate(pose.names[1:], start=1):
        d = np.linalg.norm(pose.positions[:, i] - pose.positions[:, pose.parents[i]], axis=1)
        b = sk.bone(name)
        # CMU directions are unit vectors to 6 digits: the bone spans length * |direction|
        np.testing.assert_allclose(d, b.length * np.linalg.norm(b.direction), rtol=1e-9)
    # feet below the hips, head above: the motion stands upright (Y up)
    y = pose.positions[0, :, 1]
    names = list(pose.names)
    assert y[names.index("head")] > y[names.index("root")] > y[names.index("lfoot")]


def test_euler_orders():
    R = euler_matrix(np.array([10.0, 20.0, 30.0]), "XYZ")
    Rx = euler_matrix(np.array([10.0, 0, 0]), "XYZ")
    Ry = euler_matrix(np.array([0, 20.0, 0]), "XYZ")
    Rz = euler_matrix(np.array([0, 0, 30.0]), "XYZ")
    np.testing.assert_allclose(R, Rz @ Ry @ Rx, atol=1e-12)  # extrinsic XYZ


@pytest.mark.parametrize("angle", [0.0, 45.0])
def test_radians_skeleton(angle):
    sk = chain()
    rad = make_skeleton(name="r", units=Units(angle="rad"), root=Root(), bones=sk.bones, hierarchy=sk.hierarchy)
    a = forward_kinematics(motion(sk, a__rz=angle)).positions
    b = forward_kinematics(motion(rad, a__rz=np.radians(angle))).positions
    np.testing.assert_allclose(a, b, atol=1e-12)
