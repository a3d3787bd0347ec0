"""Groups and feet on every naming scheme: CMU ASF, Mixamo (with prefixes), CMU-BVH, LAFAN1, Bandai-Namco.

Bandai-Namco-Research-Motiondataset, Bandai Namco Research Inc., CC BY-NC 4.0.
"""

from __future__ import annotations

import pytest

from mocapdmp.core import GROUPS, UnknownNameError, joint_channels, resolve_channels
from mocapdmp.core.naming import (
    GROUP_NAMES,
    UnknownSchemeError,
    describe_groups,
    feet,
    group_joints,
    match_joint,
    naming_scheme,
    resolve_groups,
)
from mocapdmp.core.skeleton import Joint
from mocapdmp.io import write_bvh
from mocapdmp.io.bvh import make_bvh_skeleton, parse_bvh, read_bvh

from ..helpers import DATA


def mixamo(prefix="mixamorig:"):
    return parse_bvh((DATA / "mixamo.bvh").read_text().replace("mixamorig:", prefix)).skeleton


def test_asf_groups_are_unchanged(cmu35_skeleton):
    r = resolve_groups(cmu35_skeleton)
    assert r.scheme == "cmu-asf" and r.prefix == "" and tuple(r.groups) == tuple(GROUPS) == GROUP_NAMES
    for g, bones in GROUPS.items():
        assert set(r.groups[g]) == set(bones)
    assert feet(cmu35_skeleton) == {"left": ("lfoot", "ltoes"), "right": ("rfoot", "rtoes")}


def test_asf_groups_on_a_smaller_skeleton(tiny_skeleton):
    assert group_joints("left-leg", tiny_skeleton) == ("lfemur", "ltibia")
    assert group_joints("right-leg", tiny_skeleton) == ()


def test_bandai_groups(bandai1):
    sk = read_bvh(bandai1 / "walk_sad_001.bvh").skeleton
    r = resolve_groups(sk)
    assert r.scheme == "bandai" and not r.unresolved
    assert r.groups["right-leg"] == ("UpperLeg_R", "LowerLeg_R", "Foot_R", "Toes_R")
    assert r.groups["left-foreleg"] == ("LowerLeg_L", "Foot_L", "Toes_L")
    assert r.groups["right-arm"] == ("UpperArm_R", "LowerArm_R", "Hand_R")
    assert r.groups["right-forearm"] == ("LowerArm_R", "Hand_R")
    assert r.groups["torso"] == ("Spine", "Chest") and r.groups["head"] == ("Neck", "Head")
    assert set(r.groups["upper-body"]) == {"Spine", "Chest", "Neck", "Head"} | {
        f"{p}_{s}" for p in ("Shoulder", "UpperArm", "LowerArm", "Hand") for s in "LR"
    }
    assert feet(sk) == {"left": ("Foot_L", "Toes_L", "Toes_L/end"), "right": ("Foot_R", "Toes_R", "Toes_R/end")}
    leg = resolve_channels("right-leg", sk)
    assert len(leg) == 24 and leg[3] == "UpperLeg_R.rz"


@pytest.mark.parametrize("prefix", ["mixamorig:", "mixamorig1:", "Character1_", ""])
def test_mixamo_groups_with_and_without_prefixes(prefix):
    sk = mixamo(prefix)
    r = resolve_groups(sk)
    assert r.scheme == "mixamo" and r.prefix == prefix and not r.unresolved
    p = prefix
    assert r.groups["right-leg"] == tuple(p + n for n in ("RightUpLeg", "RightLeg", "RightFoot", "RightToeBase", "RightToe_End"))
    assert r.groups["left-arm"] == tuple(p + n for n in ("LeftArm", "LeftForeArm", "LeftHand", "LeftHandIndex1"))
    assert r.groups["torso"] == tuple(p + n for n in ("Spine", "Spine1", "Spine2"))
    assert r.groups["head"] == tuple(p + n for n in ("Neck", "Head", "HeadTop_End"))
    assert feet(sk)["right"] == tuple(p + n for n in ("RightFoot", "RightToeBase", "RightToe_End")) + (
        f"{p}RightToe_End/end",
    )
    # joint names work with and without their prefix
    assert resolve_channels("RightUpLeg", sk) == tuple(f"{p}RightUpLeg.{d}" for d in ("rz", "rx", "ry"))
    assert resolve_channels(f"{p}Hips", sk)[0] == f"{p}Hips.tx"
    assert match_joint("rightupleg", sk) == f"{p}RightUpLeg"


def test_lafan1_and_cmu_bvh_names():
    lafan = parse_bvh(
        (DATA / "mixamo.bvh").read_text().replace("mixamorig:", "").replace("ToeBase", "Toe").replace("Toe_End", "Toe_Tip")
    ).skeleton
    assert naming_scheme(lafan) == "mixamo"
    assert group_joints("left-leg", lafan) == ("LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToe", "LeftToe_Tip")
    # CMU's BVH conversions: LowerBack below Spine, hip joints above the legs, LThumb beside the fingers
    text = (DATA / "mixamo.bvh").read_text().replace("mixamorig:", "")
    text = text.replace("JOINT Spine\n", "JOINT LowerBack\n", 1).replace("JOINT Spine2\n", "JOINT Neck1Base\n")
    cmu = parse_bvh(text).skeleton
    r = resolve_groups(cmu)
    assert r.scheme == "mixamo" and r.groups["torso"] == ("LowerBack", "Spine1", "Neck1Base")
    assert r.groups["upper-body"][0] == "LowerBack"


def test_cmu_asf_names_on_a_bvh_converted_from_asf(walk_120, tmp_path):
    back = read_bvh(write_bvh(walk_120.frames(0, 3), tmp_path / "w.bvh"))
    r = resolve_groups(back.skeleton)
    assert r.scheme == "cmu-asf"
    assert r.groups["right-leg"] == ("rfemur", "rtibia", "rfoot", "rtoes")
    assert r.feet["left"] == ("lfoot", "ltoes", "ltoes/end")  # the BVH joints sit at the bones' starts


def _unknown():
    joints = (
        Joint("Pelvis", None, (0.0, 0.0, 0.0), ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")),
        Joint("Thigh", "Pelvis", (0.0, -1.0, 0.0), ("Zrotation", "Xrotation", "Yrotation")),
        Joint("Thigh/end", "Thigh", (0.0, -1.0, 0.0), end_site=True),
    )
    return make_bvh_skeleton(joints, name="odd")


def test_unknown_scheme_lists_the_joints():
    sk = _unknown()
    assert naming_scheme(sk) is None
    r = resolve_groups(sk)
    assert r.scheme is None and r.unresolved == GROUP_NAMES
    with pytest.raises(UnknownSchemeError) as info:
        resolve_channels("right-leg", sk)
    message = str(info.value)
    assert "follows no known naming scheme (cmu-asf, mixamo, bandai)" in message
    assert "group 'right-leg'" in message and "name its joints instead: Pelvis, Thigh" in message
    assert isinstance(info.value, UnknownNameError) and "\n" not in message
    with pytest.raises(UnknownSchemeError):
        feet(sk)
    # joint names still work, and root is the body root
    assert resolve_channels("Thigh", sk) == ("Thigh.rz", "Thigh.rx", "Thigh.ry")
    assert resolve_channels("root", sk)[0] == "Pelvis.tx"
    with pytest.raises(UnknownNameError, match="unknown group 'left-toe'"):
        group_joints("left-toe", sk)


def test_unknown_names_list_joints_and_groups(bandai1):
    sk = read_bvh(bandai1 / "walk_sad_001.bvh").skeleton
    with pytest.raises(UnknownNameError) as info:
        resolve_channels("Knee_R", sk)
    assert "right-leg" in str(info.value) and "LowerLeg_R" in str(info.value)
    among = ("UpperLeg_R.rx", "LowerLeg_R.rx")
    assert resolve_channels("right-leg", sk, among=among) == among


def test_root_on_bvh_is_the_body_root(bandai1):
    sk = read_bvh(bandai1 / "walk_sad_001.bvh").skeleton
    assert resolve_channels("root", sk) == tuple(f"Hips.{d}" for d in ("tx", "ty", "tz", "rz", "rx", "ry"))
    assert resolve_channels("joint_Root", sk)[0] == "joint_Root.tx"


def test_joint_channels_leave_out_the_root_chain(bandai1):
    m = read_bvh(bandai1 / "walk_sad_001.bvh")
    chosen = joint_channels(m.values, m.channels, skeleton=m.skeleton)
    assert not any(c.startswith(("Hips.", "joint_Root.")) for c in chosen)
    assert "UpperLeg_R.rz" in chosen and "Spine.tx" not in chosen  # bone lengths are constant
    assert "Hips.rz" in joint_channels(m.values, m.channels)  # without the skeleton: only root.* is left out


def test_describe_groups(bandai1, cmu35_skeleton):
    lines = describe_groups(resolve_groups(read_bvh(bandai1 / "walk_sad_001.bvh").skeleton))
    assert lines[0] == "naming scheme: bandai" and "right-leg: UpperLeg_R LowerLeg_R Foot_R Toes_R" in lines
    assert describe_groups(resolve_groups(mixamo()))[0] == "naming scheme: mixamo (prefix 'mixamorig:' ignored)"
    assert "left foot: lfoot ltoes" in describe_groups(resolve_groups(cmu35_skeleton))
    assert describe_groups(resolve_groups(_unknown()))[1] == "right-leg: -"

