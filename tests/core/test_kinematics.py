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


@pytest.mark.parametrize("order", ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"])
def test_euler_matrix_is_scipys_extrinsic_rotation(order):
    """The reference the kinematics was first written on: scipy's extrinsic Euler angles, for every order."""
    from scipy.spatial.transform import Rotation

    angles = np.random.default_rng(0).uniform(-180.0, 180.0, size=(200, 3))
    expected = Rotation.from_euler(order.lower(), angles, degrees=True).as_matrix()
    np.testing.assert_allclose(euler_matrix(angles, order), expected, rtol=0, atol=1e-14)
    assert euler_matrix(angles.reshape(10, 20, 3), order).shape == (10, 20, 3, 3)


@pytest.mark.parametrize("angle", [0.0, 45.0])
def test_radians_skeleton(angle):
    sk = chain()
    rad = make_skeleton(name="r", units=Units(angle="rad"), root=Root(), bones=sk.bones, hierarchy=sk.hierarchy)
    a = forward_kinematics(motion(sk, a__rz=angle)).positions
    b = forward_kinematics(motion(rad, a__rz=np.radians(angle))).positions
    np.testing.assert_allclose(a, b, atol=1e-12)


# -- BVH ------------------------------------------------------------------------

import itertools  # noqa: E402

from mocapdmp.core.kinematics import bvh_local_transforms, merge_root_chain  # noqa: E402
from mocapdmp.core.skeleton import body_root, root_chain  # noqa: E402
from mocapdmp.io.bvh import parse_bvh, read_bvh, read_bvh_raw  # noqa: E402

from ..helpers import DATA  # noqa: E402

ORDERS = ["".join(p) for p in itertools.permutations("XYZ")]


def _axis_matrix(axis, degrees):
    """One elementary rotation, written out by hand."""
    t = np.radians(degrees)
    c, s = np.cos(t), np.sin(t)
    return {
        "X": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
        "Y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
        "Z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]),
    }[axis]


def _chain_text(root_order, joint_order, rows):
    names = {"X": "Xrotation", "Y": "Yrotation", "Z": "Zrotation"}
    text = (DATA / "chain.bvh").read_text()
    head = text[: text.index("MOTION")]
    head = head.replace(
        "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
        "CHANNELS 6 Xposition Yposition Zposition " + " ".join(names[a] for a in root_order),
    )
    head = head.replace("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 3 " + " ".join(names[a] for a in joint_order))
    body = "\n".join(" ".join(repr(float(v)) for v in row) for row in rows)
    return head + f"MOTION\nFrames: {len(rows)}\nFrame Time: 0.04\n{body}\n"


@pytest.mark.parametrize("order", ORDERS)
def test_bvh_chain_in_every_euler_order_against_a_hand_computation(order):
    rng = np.random.default_rng(ORDERS.index(order))
    rows = np.concatenate([rng.uniform(-5, 5, (6, 3)), rng.uniform(-180, 180, (6, 9))], axis=1)
    m = parse_bvh(_chain_text(order, order, rows))
    pose = forward_kinematics(m)
    offsets = {"mid": np.array([0, 2, 0]), "tip": np.array([0, 1, 0]), "end": np.array([0, 0.5, 0])}
    for t, row in enumerate(rows):
        # R = R_a(first) R_b(second) R_c(third), channels in the file's order
        rot = [np.linalg.multi_dot([_axis_matrix(a, v) for a, v in zip(order, row[k : k + 3])]) for k in (3, 6, 9)]
        base = row[:3]
        mid = base + rot[0] @ offsets["mid"]
        tip = mid + rot[0] @ rot[1] @ offsets["tip"]
        end = tip + rot[0] @ rot[1] @ rot[2] @ offsets["end"]
        np.testing.assert_allclose(pose.positions[t], [base, mid, tip, end], atol=1e-12)
        np.testing.assert_allclose(pose.rotations[t, 2], rot[0] @ rot[1] @ rot[2], atol=1e-12)


def test_bvh_mixed_orders_per_joint():
    rows = np.random.default_rng(7).uniform(-90, 90, (4, 12))
    m = parse_bvh(_chain_text("YXZ", "XZY", rows))
    assert m.skeleton.joint("base").rotation_order == "YXZ" and m.skeleton.joint("mid").rotation_order == "XZY"
    r = rows[0]
    R0 = _axis_matrix("Y", r[3]) @ _axis_matrix("X", r[4]) @ _axis_matrix("Z", r[5])
    R1 = _axis_matrix("X", r[6]) @ _axis_matrix("Z", r[7]) @ _axis_matrix("Y", r[8])
    tip = r[:3] + R0 @ [0, 2, 0] + R0 @ R1 @ [0, 1, 0]
    np.testing.assert_allclose(forward_kinematics(m).positions[0, 2], tip, atol=1e-12)


def test_bvh_forward_kinematics_equals_the_raw_readers_on_bandai(bandai1):
    path = bandai1 / "walk_happy_001.bvh"
    m = read_bvh(path)
    raw = read_bvh_raw(path)
    pose = forward_kinematics(m)
    assert pose.names == raw.joints and pose.parents == raw.parents
    np.testing.assert_allclose(pose.positions, raw.positions(), atol=1e-9)
    # bones keep their lengths: each joint stays |OFFSET| from its parent (position channels equal it to 1e-5)
    for i, j in enumerate(m.skeleton.joints):
        if j.parent is not None:
            d = np.linalg.norm(pose.positions[:, i] - pose.positions[:, pose.parents[i]], axis=1)
            expected = np.linalg.norm(j.offset) if i > 1 else d  # Hips: the travel
            np.testing.assert_allclose(d, expected, atol=1e-4)
    # Y up, centimetres: the base of the head is 1.2 to 1.8 m above the lowest point, the hips near 90 cm
    y = pose.positions[:, :, 1]
    assert (120 < y[:, pose.names.index("Head")] - y.min(axis=1)).all() and (y.max(axis=1) < 180).all()
    assert 80 < np.median(y[:, pose.names.index("Hips")]) < 100


def test_bvh_missing_channels_take_rest_values():
    m = read_bvh(DATA / "chain.bvh")
    part = m.select([c for c in m.channels if not c.startswith("base.t")])
    pose = forward_kinematics(part)
    np.testing.assert_allclose(pose.positions[:, 0], [[1, 2, 3]] * 3)  # the OFFSET
    p, R = bvh_local_transforms(part)
    assert p.shape == (3, 4, 3) and R.shape == (3, 4, 3, 3)


def test_body_root_and_merging_the_root_chain(bandai1):
    m = read_bvh(bandai1 / "walk_normal_002.bvh")
    sk = m.skeleton
    assert body_root(sk) == "Hips" and root_chain(sk) == ("joint_Root", "Hips")
    merged = merge_root_chain(m)
    assert np.ptp(m.column("joint_Root.tz")) > 100 and not merged.column("joint_Root.tz").any()
    a, b = forward_kinematics(m), forward_kinematics(merged)
    np.testing.assert_allclose(b.positions[:, 1:], a.positions[:, 1:], atol=1e-9)  # all but joint_Root itself
    np.testing.assert_allclose(b.rotations[:, 1:], a.rotations[:, 1:], atol=1e-12)
    assert np.abs(np.diff(merged.select(["Hips.rz", "Hips.rx", "Hips.ry"]).values, axis=0)).max() < 30
    # a file whose joint_Root is at rest comes back as it is
    still = read_bvh(bandai1 / "walk_normal_001.bvh")
    assert merge_root_chain(still) is still
    # a ROOT that carries the body itself has no chain
    simple = read_bvh(DATA / "chain.bvh")
    assert body_root(simple.skeleton) == "base" and merge_root_chain(simple) is simple
    assert body_root(chain()) == "root" and root_chain(chain()) == ("root",)  # ASF


def test_merge_needs_a_body_root_that_can_carry(bandai1):
    from mocapdmp.core import DataError

    m = read_bvh(bandai1 / "run_normal_001.bvh")
    with pytest.raises(DataError, match="lacks channels of its body root"):
        merge_root_chain(m.select([c for c in m.channels if c != "Hips.tx"]))
