"""Rotations: Euler in any order against scipy, continuity across the wrap and through gimbal lock, the coding.

Bandai-Namco-Research-Motiondataset, Bandai Namco Research Inc., CC BY-NC 4.0.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from mocapdmp.core import ConfigError, DataError
from mocapdmp.core.kinematics import forward_kinematics, merge_root_chain
from mocapdmp.core.motion import unwrap_angles
from mocapdmp.core.rotations import (
    angle_jumps,
    constant_channels,
    continuous_quat,
    decode_rotations,
    encode_rotations,
    euler_joints,
    euler_to_matrix,
    euler_to_quat,
    euler_to_rotvec,
    matrix_to_euler,
    mean_quat,
    quat_exp,
    quat_log,
    quat_mul,
    quat_to_matrix,
    rotation_coding,
    rotvec_to_euler,
)
from mocapdmp.io.bvh import read_bvh

ORDERS = ["".join(p) for p in itertools.permutations("XYZ")]


def _random_angles(rng, n):
    a = rng.uniform(-180, 180, (n, 3))
    a[:, 1] = rng.uniform(-89, 89, n)
    return a


@pytest.mark.parametrize("order", ORDERS)
def test_euler_matrix_and_quaternion_against_scipy(order):
    a = _random_angles(np.random.default_rng(1), 200)
    reference = Rotation.from_euler(order, a, degrees=True)  # upper case: intrinsic
    np.testing.assert_allclose(euler_to_matrix(a, order), reference.as_matrix(), atol=1e-12)
    q = euler_to_quat(a, order)
    xyzw = reference.as_quat()
    same = np.sign(np.einsum("ti,ti->t", q[:, [1, 2, 3, 0]], xyzw))[:, None]
    np.testing.assert_allclose(q[:, [1, 2, 3, 0]] * same, xyzw, atol=1e-12)
    np.testing.assert_allclose(quat_to_matrix(q), reference.as_matrix(), atol=1e-12)
    # a frame on its own gets the principal branch: scipy's, away from gimbal lock
    alone = np.array([matrix_to_euler(r[None], order)[0] for r in reference.as_matrix()])
    np.testing.assert_allclose(alone, a, atol=1e-9)


@pytest.mark.parametrize("order", ORDERS)
def test_principal_euler_is_scipys_as_euler(order):
    """Any rotation (not only ones made from principal angles), every order, intrinsic and, reversed, extrinsic."""
    from mocapdmp.core.rotations import principal_euler

    R = Rotation.random(500, random_state=2)
    np.testing.assert_allclose(principal_euler(R.as_matrix(), order), R.as_euler(order, degrees=True), atol=1e-9)
    extrinsic = principal_euler(R.as_matrix(), order[::-1])[:, ::-1]
    np.testing.assert_allclose(extrinsic, R.as_euler(order.lower(), degrees=True), atol=1e-9)


@pytest.mark.parametrize("order", ["X", "Y", "Z", "XY", "ZX", "YZ", "ZY"])
def test_one_and_two_axis_orders(order):
    a = np.random.default_rng(2).uniform(-170, 170, (50, len(order)))
    R = euler_to_matrix(a, order)
    np.testing.assert_allclose(R, Rotation.from_euler(order, a, degrees=True).as_matrix(), atol=1e-12)
    np.testing.assert_allclose(matrix_to_euler(R, order, start=a[0]), np.unwrap(a, period=360, axis=0), atol=1e-9)


def test_bad_orders():
    for bad in ("", "XX", "XYZX", "XQZ"):
        with pytest.raises(ConfigError, match="Euler order"):
            euler_to_matrix(np.zeros(3), bad)
    with pytest.raises(DataError, match="last axis of 3"):
        euler_to_matrix(np.zeros(2), "XYZ")


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("sign", [1, -1])
def test_continuous_euler_across_the_wrap_and_through_gimbal_lock(order, sign):
    t = np.linspace(0.0, 1.0, 401)
    # a smooth turn: the first and third angles cross +-180, the middle one passes through +-90 (lock)
    truth = np.stack([150 + 80 * t, sign * (60 + 60 * t), -170 - 50 * t], axis=1)
    R = euler_to_matrix(truth, order)
    principal = np.array([Rotation.from_matrix(r).as_euler(order, degrees=True) for r in R[10::50]])
    assert np.abs(principal).max() <= 180  # what a file would hold: wrapped, on the principal branch
    out = matrix_to_euler(R, order, start=truth[0])
    np.testing.assert_allclose(euler_to_matrix(out, order), R, atol=1e-12)  # the same rotations
    true_step = np.abs(np.diff(truth, axis=0)).max()
    assert np.abs(np.diff(out, axis=0)).max() < 2 * true_step  # no 360 wrap, no 180 branch flip
    far = np.abs(t - 0.5) > 0.02  # away from the lock the angles are the true ones
    np.testing.assert_allclose(out[far], truth[far], atol=1e-6)


def test_exact_gimbal_lock_shares_the_change():
    a = np.array([[30.0, 90.0, 10.0], [35.0, 90.0, 15.0]])  # ZXY at the lock: only a + c counts
    R = euler_to_matrix(a, "ZXY")
    out = matrix_to_euler(R, "ZXY", start=a[0])
    np.testing.assert_allclose(euler_to_matrix(out, "ZXY"), R, atol=1e-12)
    np.testing.assert_allclose(out[:, 0] + out[:, 2], a[:, 0] + a[:, 2], atol=1e-9)
    np.testing.assert_allclose(out[1], [35.0, 90.0, 15.0], atol=1e-6)  # split evenly from the start


def test_quaternion_log_exp_and_sign_continuity():
    rng = np.random.default_rng(3)
    q = euler_to_quat(_random_angles(rng, 100), "ZXY")
    np.testing.assert_allclose(quat_exp(quat_log(q)), q, atol=1e-12)
    v = rng.normal(size=(100, 3))
    np.testing.assert_allclose(quat_log(quat_exp(v * 0.5)), v * 0.5, atol=1e-12)
    np.testing.assert_allclose(quat_exp(np.zeros((1, 3))), [[1, 0, 0, 0]])
    np.testing.assert_allclose(quat_log(np.array([[-1.0, 0, 0, 0]])), [[0, 0, 0]])
    # a rotation about z through 360 degrees: quaternions change sign, the coding stays continuous
    angles = np.zeros((73, 3))
    angles[:, 0] = np.linspace(0, 350, 73)
    flipped = euler_to_quat(angles, "ZXY") * np.where(np.arange(73) % 2, -1.0, 1.0)[:, None]
    steady = continuous_quat(flipped)
    assert (np.einsum("ti,ti->t", steady[1:], steady[:-1]) > 0).all()
    v = quat_log(steady)
    np.testing.assert_allclose(v[:, 2], np.radians(angles[:, 0]), atol=1e-12)  # past pi without a jump


def test_rotvec_round_trip_near_lock_and_across_the_wrap():
    t = np.linspace(0, 1, 300)
    euler = np.stack([170 + 40 * t, 85 + 10 * t, -175 - 20 * t], axis=1)
    wrapped = (euler + 180) % 360 - 180  # as a file writes them
    assert angle_jumps(wrapped).sum() >= 2
    ref = mean_quat(euler_to_quat(wrapped, "ZXY"))
    v = euler_to_rotvec(wrapped, "ZXY", reference=ref)
    assert np.abs(np.diff(v, axis=0)).max() < 0.01  # radians per frame: continuous
    back = rotvec_to_euler(v, "ZXY", reference=ref, start=wrapped[0])
    np.testing.assert_allclose(euler_to_matrix(back, "ZXY"), euler_to_matrix(wrapped, "ZXY"), atol=1e-12)
    assert angle_jumps(back, threshold=5.0).sum() == 0


def test_mean_quat():
    rng = np.random.default_rng(4)
    centre = euler_to_quat(np.array([40.0, -20.0, 70.0]), "XYZ")
    spread = quat_exp(rng.normal(scale=0.05, size=(500, 3)))
    q = quat_mul(centre, spread) * rng.choice([-1.0, 1.0], size=(500, 1))  # either sign
    m = mean_quat(q)
    assert abs(np.dot(m, centre)) > 1 - 1e-4


def test_angle_jumps():
    a = np.array([[170.0, 0.0], [-175.0, 10.0], [-170.0, 100.0]])
    assert angle_jumps(a).tolist() == [1, 0]
    assert angle_jumps(a, threshold=80).tolist() == [1, 1]
    assert angle_jumps(unwrap_angles(a)).tolist() == [0, 0]


def _bandai(bandai1):
    return [merge_root_chain(read_bvh(p)) for p in sorted(bandai1.glob("*.bvh"))]


def test_bandai_euler_jumps_and_the_continuous_coding(bandai1):
    motions = _bandai(bandai1)
    sk = motions[0].skeleton
    angles = [c for c in sk.channels if c.rsplit(".", 1)[1].startswith("r")]
    plain = sum(int(angle_jumps(m.select(angles).values).sum()) for m in motions)
    assert plain > 100  # the hips' children sit near +-180 degrees: their angles wrap (609 in the 18 files)
    assert sum(int(angle_jumps(unwrap_angles(m.select(angles).values), threshold=90).sum()) for m in motions) == 0
    coding = rotation_coding(sk, sk.channels, [m.values for m in motions])
    assert len(coding.joints) == 22 and coding.orders == ("ZXY",) * 22
    assert coding.coded[:6] == ("joint_Root.tx", "joint_Root.ty", "joint_Root.tz", "joint_Root.vx", "joint_Root.vy", "joint_Root.vz")
    index = {c: i for i, c in enumerate(coding.coded)}
    for m in motions:
        coded = encode_rotations(m.values, coding)
        for j, order, names in zip(coding.joints, coding.orders, coding.euler):
            k = index[f"{j}.vx"]
            step = np.linalg.norm(np.diff(coded[:, k : k + 3], axis=0), axis=1)
            q = euler_to_quat(m.select(names).values, order)
            turn = 2 * np.arccos(np.clip(np.abs(np.einsum("ti,ti->t", q[1:], q[:-1])), 0, 1))
            # the coding moves no more than the joint turns (up to the log map's stretch): no jumps
            assert (step <= 1.2 * turn + 1e-9).all(), (m.name, j)
        back = decode_rotations(coded, coding, start=m.values[0])
        np.testing.assert_allclose(
            forward_kinematics(m.replace(values=back)).positions, forward_kinematics(m).positions, atol=1e-9
        )
        # the file's values, unwrapped: the same branch as the file, no wraps
        cols = [sk.channel_index[c] for c in angles]
        expected = m.values.copy()
        expected[:, cols] = unwrap_angles(expected[:, cols])
        np.testing.assert_allclose(back, expected, atol=1e-6)


def test_coding_choices_and_errors(bandai1):
    m = read_bvh(bandai1 / "walk_normal_001.bvh")
    sk = m.skeleton
    coding = rotation_coding(sk, sk.channels, joints=["UpperLeg_R"])
    assert coding.joints == ("UpperLeg_R",) and np.allclose(coding.reference, [[1, 0, 0, 0]])
    coded = encode_rotations(m.values, coding)
    i = coding.coded.index("UpperLeg_L.rz")
    np.testing.assert_allclose(coded[:, i], unwrap_angles(m.column("UpperLeg_L.rz")[:, None])[:, 0])  # copied, unwrapped
    with pytest.raises(DataError, match="no three rotation channels"):
        rotation_coding(sk, [c for c in sk.channels if c != "Hips.rx"], joints=["Hips"])
    with pytest.raises(DataError, match="expected values of shape"):
        encode_rotations(m.values[:, :5], coding)


def test_coding_on_an_asf_skeleton(walk_120):
    sk = walk_120.skeleton
    joints = euler_joints(sk, sk.channels)
    assert joints["lfemur"] == ("ZYX", ("lfemur.rz", "lfemur.ry", "lfemur.rx"))  # axis XYZ, extrinsic
    assert joints["root"] == ("ZYX", ("root.RZ", "root.RY", "root.RX"))
    coding = rotation_coding(sk, sk.channels, [walk_120.values])
    coded = encode_rotations(walk_120.values, coding)
    back = decode_rotations(coded, coding, start=walk_120.values[0])
    a = forward_kinematics(walk_120).positions
    b = forward_kinematics(walk_120.replace(values=back)).positions
    np.testing.assert_allclose(b, a, atol=1e-9)


def test_constant_channels_are_the_bone_lengths(bandai1):
    motions = _bandai(bandai1)
    sk = motions[0].skeleton
    fill = constant_channels([m.values for m in motions], sk.channels)
    positions = [c for c in sk.channels if c.rsplit(".", 1)[1].startswith("t")]
    varying = [c for c in positions if c not in fill]
    # Hips travels; LowerLeg_R's local position differs by 0.04 cm between two of the file's calibrations
    assert varying == ["Hips.tx", "Hips.ty", "Hips.tz", "LowerLeg_R.ty", "LowerLeg_R.tz"]
    assert fill["Spine.tx"] == pytest.approx(15.7357) and fill["joint_Root.tz"] == 0.0
    assert not any(c.rsplit(".", 1)[1].startswith("r") for c in fill)
    # looser, half a millimetre: every bone length is a fill value
    loose = constant_channels([m.values for m in motions], sk.channels, tol=0.05)
    assert [c for c in positions if c not in loose] == ["Hips.tx", "Hips.ty", "Hips.tz"]
    # the unmerged files move joint_Root in two of them
    raw = [read_bvh(p).values for p in sorted(bandai1.glob("*.bvh"))]
    assert "joint_Root.tz" not in constant_channels(raw, sk.channels)


def test_missing_frames_are_bridged():
    t = np.linspace(0, 1, 50)
    euler = np.stack([160 + 60 * t, 10 * t, -20 * t], axis=1)
    wrapped = (euler + 180) % 360 - 180
    wrapped[20:23] = np.nan
    v = euler_to_rotvec(wrapped, "ZXY")
    assert np.isnan(v[20:23]).all() and np.isfinite(np.delete(v, [20, 21, 22], axis=0)).all()
    assert np.linalg.norm(v[23] - v[19]) < 0.2  # the same hemisphere across the gap
    back = rotvec_to_euler(v, "ZXY", start=wrapped[0])
    keep = np.isfinite(back).all(axis=1)
    np.testing.assert_allclose(back[keep], euler[keep], atol=1e-9)
    one = matrix_to_euler(euler_to_matrix(wrapped[:, :1], "Z"), "Z", start=wrapped[0, :1])
    np.testing.assert_allclose(one[keep], euler[keep, :1], atol=1e-9)
