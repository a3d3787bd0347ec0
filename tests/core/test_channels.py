from __future__ import annotations

import numpy as np
import pytest

from mocapdmp.core import GROUPS, UnknownNameError, joint_channels, resolve_channels


def test_fifty_joint_channels_on_subject_35(walk_120):
    chosen = joint_channels(walk_120.values, walk_120.channels)
    assert len(chosen) == 50
    dropped = set(walk_120.channels) - set(chosen)
    assert dropped == {
        "root.TX", "root.TY", "root.TZ", "root.RX", "root.RY", "root.RZ",
        "lclavicle.ry", "lclavicle.rz", "rclavicle.ry", "rclavicle.rz", "lfingers.rx", "rfingers.rx",
    }  # fmt: skip


def test_fifty_joint_channels_on_all_30fps_trials(cmu35_30fps):
    motions = list(cmu35_30fps.values())
    assert len(joint_channels([m.values for m in motions], motions[0].channels)) == 50


def test_resolve_bone_channel_and_group(cmu35_skeleton):
    sk = cmu35_skeleton
    assert resolve_channels("rtibia", sk) == ("rtibia.rx",)
    assert resolve_channels(["rtibia.rx", "rtibia"], sk) == ("rtibia.rx",)
    leg = resolve_channels("right-leg", sk)
    assert leg == ("rfemur.rx", "rfemur.ry", "rfemur.rz", "rtibia.rx", "rfoot.rx", "rfoot.rz", "rtoes.rx")
    assert len(resolve_channels("right-forearm", sk)) == 6
    assert len(resolve_channels("right-foreleg", sk)) == 4
    body = resolve_channels("upper-body", sk)
    assert {c.split(".")[0] for c in body} == set(GROUPS["upper-body"])
    assert resolve_channels("root", sk)[0] == "root.TX"


def test_protocol_upper_body_is_thirty_channels(cmu35_skeleton):
    names = ["thorax", "lowerneck", "upperneck", "head", "lhumerus", "rhumerus", "lradius", "rradius",
             "lwrist", "rwrist", "lhand", "rhand", "lthumb", "rthumb"]  # fmt: skip
    assert len(resolve_channels(names, cmu35_skeleton)) == 30


def test_unknown_name_lists_valid(cmu35_skeleton):
    with pytest.raises(UnknownNameError) as info:
        resolve_channels("right-elbow", cmu35_skeleton)
    assert "right-elbow" in str(info.value) and "right-forearm" in str(info.value) and "rtibia" in str(info.value)


def test_among_limits_selection(cmu35_skeleton):
    among = ("rtibia.rx", "rfemur.rx")
    assert resolve_channels("right-leg", cmu35_skeleton, among=among) == ("rfemur.rx", "rtibia.rx")
    with pytest.raises(UnknownNameError, match="no modelled channel"):
        resolve_channels("lhumerus", cmu35_skeleton, among=among)


def test_threshold():
    v = np.zeros((10, 2))
    v[:, 1] = np.linspace(0, 1e-2, 10)
    assert joint_channels(v, ["a.rx", "b.rx"]) == ("b.rx",)
    assert joint_channels(v, ["a.rx", "b.rx"], threshold=1.0) == ()
