"""The contact correction on analytic cases: a body pushed out of the floor, a sliding foot held still by IK."""

from __future__ import annotations

import numpy as np
import pytest

from mocapdmp.core import Motion
from mocapdmp.core.contacts import Ground, learn_ground, measure
from mocapdmp.core.kinematics import forward_kinematics
from mocapdmp.models.ground import _smooth_lift, correct, legs, lock_offsets

from ..core.test_contacts import legs_skeleton


def bent(sk, *, speed_units=1.0, frames=31, fps=30.0, femur=-25.0, knee=50.0, drop=0.0):
    """Knees bent, feet flat on the floor at y = 0; the root moves forward at ``speed_units``/s (drop: lower by that)."""
    v = np.zeros((frames, len(sk.channels)))
    for side in "lr":
        v[:, sk.channels.index(f"{side}femur.rx")] = femur
        v[:, sk.channels.index(f"{side}tibia.rx")] = knee
        v[:, sk.channels.index(f"{side}foot.rx")] = -(femur + knee)  # the foot stays level
    m = Motion(values=v, channels=sk.channels, fps=fps, skeleton=sk, name="bent")
    pose = forward_kinematics(m.frames(0, 1))
    lowest = pose.positions[0, [pose.names.index(n) for n in ("lfoot", "ltoes")], 1].min()
    v[:, sk.channels.index("root.TY")] = -lowest - drop
    v[:, sk.channels.index("root.TZ")] = speed_units * np.arange(frames) / fps
    return m.replace(values=v)


def flat_ground(sk) -> Ground:
    from mocapdmp.core.contacts import foot_points

    points, sides = foot_points(sk)
    return Ground(up=1, floor=0.0, points=points, sides=sides, rest=np.zeros(len(points)), metres_per_unit=sk.metres_per_unit)


def test_the_legs_of_a_cmu_style_skeleton_are_found():
    sk = legs_skeleton()
    found = legs(sk, forward_kinematics(bent(sk).frames(0, 1)))
    assert [(g.side, g.thigh, g.shank, g.foot) for g in found] == [
        ("left", "lfemur", "ltibia", "lfoot"), ("right", "rfemur", "rtibia", "rfoot")]  # fmt: skip


def test_a_foot_that_slides_at_a_known_speed_is_held_still():
    sk = legs_skeleton()
    m = bent(sk, speed_units=1.0)  # 1 unit/s over 1 s: the planted feet would slide 1 unit
    ground = flat_ground(sk)
    before = measure(m, ground)
    assert before.skating == pytest.approx(1.0 * sk.metres_per_unit, rel=1e-6)
    fixed = correct(m, ground)
    assert fixed.unreached_frames == 0 and fixed.locked_frames == 2 * (m.n_frames - 1)
    pose = forward_kinematics(fixed.motion)
    for name in ("lfoot", "ltoes", "rfoot", "rtoes"):
        p = pose.positions[:, pose.names.index(name)]
        np.testing.assert_allclose(p, np.broadcast_to(p[0], p.shape), atol=1e-9, err_msg=name)  # it does not move at all
    after = measure(fixed.motion, ground)
    assert after.skating == pytest.approx(0.0, abs=1e-9) and after.frames_below == 0
    # the body still travels, on legs of unchanged length; only leg channels changed
    assert after.root_speed == pytest.approx(before.root_speed, rel=1e-12)
    changed = {c for c, d in zip(m.channels, np.abs(fixed.motion.values - m.values).max(axis=0)) if d > 1e-9}
    assert changed <= {f"{s}{b}.{a}" for s in "lr" for b in ("femur", "tibia", "foot") for a in ("rx", "ry", "rz")}
    assert {"lfemur.rx", "ltibia.rx"} <= changed


def test_a_body_in_the_floor_is_raised_out_of_it():
    sk = legs_skeleton(length_unit=0.45)
    m = bent(sk, speed_units=0.0, drop=0.4)  # 0.4 units = 22.6 mm below the floor in every frame
    ground = flat_ground(sk)
    assert measure(m, ground).lowest_mm == pytest.approx(-0.4 * sk.metres_per_unit * 1000)
    fixed = correct(m, ground, lock=False)
    after = measure(fixed.motion, ground)
    assert after.lowest_mm == pytest.approx(0.0, abs=1e-9) and after.frames_below == 0
    assert fixed.lifted_frames == m.n_frames


def test_the_lift_covers_every_frame_and_is_smooth():
    need = np.zeros(40)
    need[18:22] = [0.01, 0.03, 0.02, 0.005]
    lift = _smooth_lift(need, 3)
    assert (lift >= need - 1e-15).all()
    assert np.abs(np.diff(lift)).max() <= 0.03 / 7 + 1e-12  # a running mean of 7 frames: at most 1/7 of the peak per frame


def test_lock_offsets_cancel_the_slide_and_release_linearly():
    x = np.zeros((10, 1, 2))
    x[:, 0, 0] = 0.1 * np.arange(10)  # the foot slides 0.1 per frame
    c = np.zeros((10, 1), dtype=bool)
    c[:5] = True
    D = lock_offsets(x, c, blend_frames=4)
    np.testing.assert_allclose((x[:5, 0] + D[:5])[:, 0], 0.0, atol=1e-12)  # held where it touched down
    np.testing.assert_allclose(D[4:9, 0], -0.4 * np.array([1, 0.75, 0.5, 0.25, 0.0]), atol=1e-12)


def test_cmu_trials_need_no_correction(cmu35):
    from mocapdmp.io import read_amc, read_asf

    sk = read_asf(cmu35 / "35.asf")
    walk = read_amc(cmu35 / "30fps" / "35_02.amc", sk, fps=30)
    ground = learn_ground([walk])
    fixed = correct(walk, ground)
    assert fixed.lifted_frames == 0
    # the source's own slow roll of the foot is held still; bones keep their lengths
    assert measure(fixed.motion, ground).skating < 0.02
    np.testing.assert_allclose(fixed.motion.column("root.TX"), walk.column("root.TX"))


def test_a_bvh_walk_that_travels_too_fast_gets_its_feet_held(bandai1):
    """Bandai-Namco (BVH, 3-dof knees): the Hips travel 20% too far, the correction holds the feet, bones keep their lengths."""
    from mocapdmp.io.bvh import read_bvh

    m = read_bvh(bandai1 / "walk_normal_001.bvh")
    ground = learn_ground([m])
    v = np.array(m.values)
    for c in ("Hips.tx", "Hips.tz"):
        i = m.channels.index(c)
        v[:, i] = v[0, i] + 1.2 * (v[:, i] - v[0, i])
    fast = m.replace(values=v)
    assert measure(fast, ground).skating > 0.2
    fixed = correct(fast, ground)
    after = measure(fixed.motion, ground)
    assert after.skating < 0.05 and after.frames_below == 0
    assert after.root_speed == pytest.approx(measure(fast, ground).root_speed, rel=1e-12)
    a, b = forward_kinematics(fast), forward_kinematics(fixed.motion)
    for i, p in enumerate(a.parents):
        if p >= 0:
            da = np.linalg.norm(a.positions[:, i] - a.positions[:, p], axis=1)
            np.testing.assert_allclose(np.linalg.norm(b.positions[:, i] - b.positions[:, p], axis=1), da, atol=1e-6)
