"""Floor, contacts and the physics measures against analytic cases and an independent forward kinematics."""

from __future__ import annotations

import numpy as np
import pytest

from mocapdmp.core import Motion
from mocapdmp.core.contacts import (
    CONTACT_HEIGHT,
    NoFeetError,
    contacts,
    foot_points,
    learn_ground,
    measure,
)
from mocapdmp.core.kinematics import forward_kinematics
from mocapdmp.core.skeleton import Bone, Root, Units
from mocapdmp.io import read_amc, read_asf
from mocapdmp.io.asf import make_skeleton


def legs_skeleton(length_unit: float = 1.0):
    """Two straight legs under the root: hipjoint 1 sideways, femur 4 and tibia 4 down, foot 1 and toes 0.5 forward."""
    bones, hierarchy, i = [], [], 1
    for side, x in (("l", 1.0), ("r", -1.0)):
        spec = [
            (f"{side}hipjoint", "root", (x, 0.0, 0.0), 1.0, ()),
            (f"{side}femur", f"{side}hipjoint", (0.0, -1.0, 0.0), 4.0, ("rx", "ry", "rz")),
            (f"{side}tibia", f"{side}femur", (0.0, -1.0, 0.0), 4.0, ("rx",)),
            (f"{side}foot", f"{side}tibia", (0.0, 0.0, 1.0), 1.0, ("rx", "rz")),
            (f"{side}toes", f"{side}foot", (0.0, 0.0, 1.0), 0.5, ("rx",)),
        ]
        for name, parent, d, length, dof in spec:
            bones.append(Bone(id=i, name=name, direction=d, length=length, axis=(0.0, 0.0, 0.0), dof=dof,
                              limits=tuple((-180.0, 180.0) for _ in dof)))  # fmt: skip
            hierarchy.append((parent, name))
            i += 1
    grouped: dict[str, list[str]] = {}
    for parent, child in hierarchy:
        grouped.setdefault(parent, []).append(child)
    return make_skeleton(name="legs", units=Units(length=length_unit), root=Root(), bones=tuple(bones),
                         hierarchy=tuple((p, tuple(c)) for p, c in grouped.items()))  # fmt: skip


def sliding(sk, *, speed_units, fps=30.0, frames=31, height=8.0):
    """The root moves forward (+Z) at ``speed_units`` per second at ``height``; legs straight, feet flat."""
    v = np.zeros((frames, len(sk.channels)))
    t = np.arange(frames) / fps
    v[:, sk.channels.index("root.TZ")] = speed_units * t
    v[:, sk.channels.index("root.TY")] = height
    return Motion(values=v, channels=sk.channels, fps=fps, skeleton=sk, name="slide")


def test_the_feet_of_a_cmu_skeleton_are_ball_and_toe_tip_per_side(cmu35):
    points, sides = foot_points(read_asf(cmu35 / "35.asf"))
    assert points == ("lfoot", "ltoes", "rfoot", "rtoes")
    assert sides == ("left", "left", "right", "right")


def test_a_skeleton_without_feet_is_refused_with_a_clear_message():
    sk = make_skeleton(name="stick", units=Units(), root=Root(),
                       bones=(Bone(id=1, name="pole", direction=(0.0, 1.0, 0.0), length=1.0, axis=(0.0, 0.0, 0.0)),),
                       hierarchy=(("root", ("pole",)),))  # fmt: skip
    with pytest.raises(NoFeetError, match="stick.*no left and no right foot"):
        foot_points(sk)


def test_a_foot_that_slides_at_a_known_speed():
    # one unit is 1 / 0.45 inch: 0.05644 m; the root moves 20 units/s, 1.1289 m/s, and the rigid legs with it
    sk = legs_skeleton(length_unit=0.45)
    m = sliding(sk, speed_units=20.0)
    ground = learn_ground([m])
    mpu = 0.0254 / 0.45
    assert ground.metres_per_unit == pytest.approx(mpu)
    # straight legs: ball and toe tip at 8 - 4 - 4 = 0 units; the floor is there, rest heights 0
    assert ground.floor == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(ground.rest, 0.0, atol=1e-12)
    p = measure(m, ground)
    assert p.skating == pytest.approx(20.0 * mpu, rel=1e-9)
    assert p.root_speed == pytest.approx(20.0 * mpu, rel=1e-9)
    assert p.contact_fraction == 1.0 and p.frames_below == 0 and p.lowest_mm == pytest.approx(0.0, abs=1e-9)
    # the same motion 10 mm lower: every frame is 10 mm below the floor
    lower = m.replace(values=m.values - np.where(np.array(sk.channels) == "root.TY", 0.010 / mpu, 0.0))
    q = measure(lower, ground)
    assert q.lowest_mm == pytest.approx(-10.0, abs=1e-9) and q.frames_below == m.n_frames
    assert q.penetration_mm == pytest.approx(10.0, abs=1e-9)
    # and 30 mm higher: it floats, no contact
    higher = m.replace(values=m.values + np.where(np.array(sk.channels) == "root.TY", 0.030 / mpu, 0.0))
    r = measure(higher, ground)
    assert r.float_mm == pytest.approx(30.0, abs=1e-9) and r.contact_fraction == 0.0 and np.isnan(r.skating)


def test_a_planted_foot_does_not_skate():
    sk = legs_skeleton()
    m = sliding(sk, speed_units=0.0)
    p = measure(m, learn_ground([m]))
    assert p.skating == 0.0 and p.root_speed == 0.0


def test_contacts_follow_the_height_and_speed_thresholds():
    h = np.array([[0.0, 0.02], [CONTACT_HEIGHT * 0.99 + 0.02, 0.02 + CONTACT_HEIGHT * 1.01]])
    rest = np.array([0.0, 0.02])
    np.testing.assert_array_equal(contacts(h, rest), [[True, True], [False, False]])
    speed = np.array([[0.1, 0.9]])
    np.testing.assert_array_equal(contacts(h[:1], rest, speed=speed, speed_limit=0.5), [[True, False]])


def _elementary(axis, degrees):
    t = np.radians(degrees)
    c, s = np.cos(t), np.sin(t)
    return {"x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]), "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]  # fmt: skip


def _independent_fk(sk, frame: dict[str, float]) -> dict[str, np.ndarray]:
    """The Acclaim convention written out from scratch: R_b = R_parent C M C^T, end = start + R_b d L."""

    def extrinsic(angles, order):
        R = np.eye(3)
        for axis, a in zip(order.lower(), angles):
            R = _elementary(axis, a) @ R  # extrinsic: each later rotation about the fixed axes, applied on the left
        return R

    root_order = "".join(d[1] for d in sk.root.order if d.startswith("R"))
    C = extrinsic(sk.root.orientation, sk.root.axis)
    M = extrinsic([frame[f"root.R{a}"] for a in root_order], root_order)
    R = {"root": C @ M @ C.T}
    end = {"root": np.array([frame["root.TX"], frame["root.TY"], frame["root.TZ"]]) + np.asarray(sk.root.position)}
    todo = ["root"]
    while todo:
        parent = todo.pop(0)
        for child in sk.children.get(parent, ()):
            b = sk.bone(child)
            C = extrinsic(b.axis, b.axis_order)
            angles = [frame.get(f"{child}.r{a.lower()}", 0.0) for a in b.axis_order]
            R[child] = R[parent] @ C @ extrinsic(angles, b.axis_order) @ C.T
            end[child] = end[parent] + R[child] @ (np.asarray(b.direction) * b.length)
            todo.append(child)
    return end


def test_forward_kinematics_equals_an_independent_computation_on_cmu(cmu35):
    sk = read_asf(cmu35 / "35.asf")
    m = read_amc(cmu35 / "30fps" / "35_19.amc", sk, fps=30)
    pose = forward_kinematics(m)
    for t in (0, 17, m.n_frames - 1):
        frame = dict(zip(m.channels, m.values[t]))
        ref = _independent_fk(sk, frame)
        for i, name in enumerate(pose.names):
            np.testing.assert_allclose(pose.positions[t, i], ref[name], atol=1e-9, err_msg=f"{name}, frame {t}")
    # and the bones keep their ASF lengths in every frame
    for i, name in enumerate(pose.names[1:], start=1):
        d = np.linalg.norm(pose.positions[:, i] - pose.positions[:, pose.parents[i]], axis=1)
        b = sk.bone(name)
        np.testing.assert_allclose(d, b.length * np.linalg.norm(b.direction), rtol=1e-9)


def test_cmu_walks_and_runs_stand_on_their_floor(cmu35):
    sk = read_asf(cmu35 / "35.asf")
    walks = [read_amc(cmu35 / "30fps" / f"35_{n:02d}.amc", sk, fps=30) for n in (1, 2, 3, 4, 5, 6)]
    runs = [read_amc(cmu35 / "30fps" / f"35_{n:02d}.amc", sk, fps=30) for n in (17, 19, 20, 21, 22, 23)]
    ground = learn_ground(walks + runs)
    assert ground.up == 1
    # CMU's floor is y = 0; the lowest foot point of these trials is a toe tip 5 mm above it
    assert 0.004 < ground.floor * ground.metres_per_unit < 0.006
    for m in walks + runs:
        p = measure(m, ground)
        assert p.lowest_mm >= 0 and p.frames_below == 0
        assert p.skating < 0.25  # the source's own roll of the foot at 30 fps
    speeds = [measure(m, ground).root_speed for m in walks], [measure(m, ground).root_speed for m in runs]
    assert 1.1 < np.mean(speeds[0]) < 1.4 and 3.0 < np.mean(speeds[1]) < 3.7
