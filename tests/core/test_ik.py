"""Two-bone IK against analytic cases: known targets reached exactly, lengths kept, the knee on its hinge."""

from __future__ import annotations

import numpy as np
import pytest

from mocapdmp.core.ik import axis_angle_matrix, rotation_between, two_bone_ik


def leg(n=1):
    """A vertical leg: hip at the origin, knee 0.5 below, ankle 0.4 below that; the knee hinges about x."""
    hip = np.zeros((n, 3))
    knee = np.tile([0.0, -0.5, 0.0], (n, 1))
    ankle = np.tile([0.0, -0.9, 0.0], (n, 1))
    hinge = np.tile([1.0, 0.0, 0.0], (n, 1))
    return hip, knee, ankle, hinge


def test_rodrigues_matches_the_elementary_rotation():
    for angle in (0.3, -1.2, np.pi / 2):
        c, s = np.cos(angle), np.sin(angle)
        Rx = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        np.testing.assert_allclose(axis_angle_matrix(np.array([2.0, 0, 0]), np.array(angle)), Rx, atol=1e-15)


@pytest.mark.parametrize("a,b", [([1, 0, 0], [0, 1, 0]), ([0, 0, 1], [0, 0, -1]), ([1, 2, 3], [-2, 0.5, 1]), ([1, 0, 0], [1, 0, 0])])
def test_rotation_between_turns_a_onto_b(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    Q = rotation_between(a, b)
    np.testing.assert_allclose(Q @ Q.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(Q), 1.0, atol=1e-12)
    np.testing.assert_allclose(Q @ (a / np.linalg.norm(a)), b / np.linalg.norm(b), atol=1e-12)


def test_a_target_straight_up_is_reached_by_the_knee_angle_of_the_law_of_cosines():
    hip, knee, ankle, hinge = leg()
    target = np.array([[0.0, -0.7, 0.0]])
    sol = two_bone_ik(hip, knee, ankle, target, hinge)
    np.testing.assert_allclose(sol.ankle, target, atol=1e-12)
    assert sol.reached.all()
    # law of cosines: the knee's interior angle gamma with 0.7^2 = 0.5^2 + 0.4^2 - 2 0.5 0.4 cos(gamma)
    gamma = np.arccos((0.5**2 + 0.4**2 - 0.7**2) / (2 * 0.5 * 0.4))
    np.testing.assert_allclose(abs(sol.bend[0]), np.pi - gamma, atol=1e-12)
    # bones keep their lengths and the knee stays in the plane normal to the hinge (x = 0)
    np.testing.assert_allclose(np.linalg.norm(sol.knee - hip, axis=1), 0.5, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(sol.ankle - sol.knee, axis=1), 0.4, atol=1e-12)
    np.testing.assert_allclose(sol.knee[:, 0], 0.0, atol=1e-12)


def test_known_targets_in_front_are_reached_exactly():
    rng = np.random.default_rng(3)
    n = 50
    hip, knee, ankle, hinge = leg(n)
    # targets in the sagittal plane (x = 0) within reach
    r = rng.uniform(0.2, 0.85, n)
    a = rng.uniform(-0.8, 0.8, n)
    target = np.stack([np.zeros(n), -r * np.cos(a), r * np.sin(a)], axis=1)
    sol = two_bone_ik(hip, knee, ankle, target, hinge)
    np.testing.assert_allclose(sol.ankle, target, atol=1e-12)
    assert sol.reached.all()
    # the new rotations move the old bone vectors onto the new bones
    R = np.broadcast_to(np.eye(3), (n, 3, 3))
    thigh = sol.thigh(R) @ np.array([0.0, -0.5, 0.0])
    shank = sol.shank(R, hinge) @ np.array([0.0, -0.4, 0.0])
    np.testing.assert_allclose(hip + thigh, sol.knee, atol=1e-12)
    np.testing.assert_allclose(sol.knee + shank, sol.ankle, atol=1e-12)


def test_an_unreachable_target_is_approached_along_its_direction():
    hip, knee, ankle, hinge = leg()
    target = np.array([[0.0, -2.0, 0.0]])
    sol = two_bone_ik(hip, knee, ankle, target, hinge)
    assert not sol.reached.any()
    np.testing.assert_allclose(sol.ankle[0, [0, 2]], 0.0, atol=1e-9)
    assert 0.899 < -sol.ankle[0, 1] <= 0.9


def test_the_current_ankle_as_target_changes_nothing():
    hip, _, _, hinge = leg()
    knee = np.array([[0.0, -0.45, 0.2]])
    ankle = knee + np.array([[0.0, -0.4, -0.05]])
    sol = two_bone_ik(hip, knee, ankle, ankle, hinge)
    np.testing.assert_allclose(sol.swing[0], np.eye(3), atol=1e-12)
    np.testing.assert_allclose(sol.bend, 0.0, atol=1e-12)
    np.testing.assert_allclose(sol.knee, knee, atol=1e-12)
