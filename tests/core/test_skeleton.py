"""The one Skeleton type: ASF skeletons as before, BVH skeletons with joints, offsets, channel layout and units."""

from __future__ import annotations

import pytest

from mocapdmp.core import DataError, UnknownNameError
from mocapdmp.core.skeleton import Units, body_root, root_chain, travel_channels
from mocapdmp.io.bvh import read_bvh

from ..helpers import DATA


def test_asf_skeleton_fields(cmu35_skeleton):
    sk = cmu35_skeleton
    assert sk.kind == "asf" and not sk.is_bvh and sk.joints == () and sk.bvh_text == "" and sk.up_axis == "Y"
    assert sk.joint_names == ("root", *sk.bone_names) and sk.root_joint == "root"
    assert sk.metres_per_unit == pytest.approx(0.0254 / 0.45) and sk.units.metres_per_unit is None
    assert body_root(sk) == "root" and root_chain(sk) == ("root",)
    assert travel_channels(sk) == {"tx": "root.TX", "ty": "root.TY", "tz": "root.TZ", "rx": "root.RX", "ry": "root.RY", "rz": "root.RZ"}
    assert sk.units == Units(mass=1.0, length=0.45, angle="deg")


def test_bvh_skeleton_fields():
    sk = read_bvh(DATA / "conventions.bvh").skeleton
    assert sk.kind == "bvh" and sk.bones == () and sk.asf_text == "" and sk.bvh_text.startswith("HIERARCHY\r\n")
    assert sk.name == "conventions" and sk.root_joint == "Hips" and sk.topological_order() == (
        "Hips", "Spine_001", "Leg", "Neck", "Knee", "Ankle",
    )  # fmt: skip
    assert sk.dof_of("Leg") == ("tx", "ty", "tz", "rz", "ry", "rx") and sk.dof_of("Neck") == ()
    assert sk.joint("Leg").position_axes == "XYZ" and sk.joint("Leg").offset == (5.0, 0.0, 0.0)
    assert sk.hierarchy == (("Hips", ("Spine_001", "Leg")), ("Spine_001", ("Neck",)), ("Leg", ("Knee",)), ("Knee", ("Ankle",)))
    assert "Hips" not in sk.parents and sk.children["Ankle"] == ()
    assert travel_channels(sk)["ty"] == "Hips.ty" and travel_channels(sk, "Ankle") == {"rx": "Ankle.rx"}
    with pytest.raises(UnknownNameError, match="unknown joint 'Arm'; valid: Hips, Spine_001"):
        sk.joint("Arm")
    with pytest.raises(UnknownNameError):
        sk.bone("Leg")  # BVH skeletons have joints, not ASF bones


def test_same_structure_across_kinds_and_offsets(bandai1, cmu35_skeleton):
    a = read_bvh(bandai1 / "walk_normal_001.bvh").skeleton
    b = read_bvh(bandai1 / "walk_active_001.bvh").skeleton  # other End Site and LowerLeg_R offsets
    assert a.joints != b.joints and a.same_structure(b)
    assert not a.same_structure(cmu35_skeleton) and not cmu35_skeleton.same_structure(a)
    assert not a.same_structure(read_bvh(DATA / "chain.bvh").skeleton)


def test_skeleton_checks_kind_and_up_axis(cmu35_skeleton):
    import dataclasses

    with pytest.raises(DataError, match="kind"):
        dataclasses.replace(cmu35_skeleton, kind="c3d")
    with pytest.raises(DataError, match="up axis"):
        dataclasses.replace(cmu35_skeleton, up_axis="W")


def test_body_root_of_an_unbranched_chain_is_the_root():
    from mocapdmp.core.skeleton import Joint
    from mocapdmp.io.bvh import make_bvh_skeleton

    six = ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
    arm = make_bvh_skeleton(
        (Joint("Shoulder", None, (0.0, 0.0, 0.0), six), Joint("Elbow", "Shoulder", (1.0, 0.0, 0.0), six),
         Joint("Wrist", "Elbow", (1.0, 0.0, 0.0), six), Joint("Wrist/end", "Wrist", (0.5, 0.0, 0.0), end_site=True))
    )  # fmt: skip
    assert body_root(arm) == "Shoulder" and root_chain(arm) == ("Shoulder",)
