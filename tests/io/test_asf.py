from __future__ import annotations

from pathlib import Path

import pytest

from mocapdmp.core import ParseError, UnknownNameError
from mocapdmp.io import parse_asf, read_asf, write_asf
from mocapdmp.io.asf import format_asf, make_skeleton


def test_cmu_skeleton_parsed(cmu35_skeleton):
    sk = cmu35_skeleton
    assert sk.name == "VICON"
    assert sk.units.length == 0.45 and sk.units.angle == "deg"
    assert sk.root.order == ("TX", "TY", "TZ", "RX", "RY", "RZ")
    assert len(sk.bones) == 30
    femur = sk.bone("lfemur")
    assert femur.id == 2
    assert femur.direction == (0.34202, -0.939693, 0.0)
    assert femur.length == pytest.approx(7.41015)
    assert femur.axis == (0.0, 0.0, 20.0) and femur.axis_order == "XYZ"
    assert femur.dof == ("rx", "ry", "rz")
    assert femur.limits == ((-160.0, 20.0), (-70.0, 70.0), (-60.0, 70.0))
    assert sk.parents["lfemur"] == "lhipjoint" and sk.parents["lhipjoint"] == "root"
    assert sk.children["thorax"] == ("lowerneck", "lclavicle", "rclavicle")
    assert len(sk.channels) == 62
    assert sk.channels[:7] == ("root.TX", "root.TY", "root.TZ", "root.RX", "root.RY", "root.RZ", "lfemur.rx")
    assert sk.topological_order()[0] == "root"


def test_unknown_bone_lists_valid(cmu35_skeleton):
    with pytest.raises(UnknownNameError, match="rtibia"):
        cmu35_skeleton.bone("knee")


def test_write_is_byte_for_byte(cmu35, cmu35_skeleton, tmp_path: Path):
    out = write_asf(cmu35_skeleton, tmp_path / "s.asf")
    assert out.read_bytes() == (cmu35 / "35.asf").read_bytes()


def test_format_roundtrip(cmu35_skeleton):
    sk = cmu35_skeleton
    again = make_skeleton(
        name=sk.name, units=sk.units, root=sk.root, bones=sk.bones, hierarchy=sk.hierarchy
    )
    assert again.channels == sk.channels
    assert again.bones == sk.bones
    assert again.hierarchy == sk.hierarchy
    assert parse_asf(format_asf(name="x", units=sk.units, root=sk.root, bones=sk.bones, hierarchy=sk.hierarchy)).bones == sk.bones


@pytest.mark.parametrize(
    ("edit", "line", "match"),
    [
        (("length 7.5", "length seven"), 27, "expected a number"),
        (("dof rx ry rz", "dof rx qq rz"), 29, "dof"),
        (("lfemur ltibia", "lfemur lknee"), 47, "lknee"),
    ],
)
def test_malformed_asf(tiny_asf: Path, tmp_path: Path, edit, line, match):
    bad = tmp_path / "bad.asf"
    bad.write_text(tiny_asf.read_text().replace(*edit))
    with pytest.raises(ParseError, match=match) as info:
        read_asf(bad)
    assert info.value.line == line
    assert str(bad) in str(info.value)


def test_not_an_asf(tmp_path: Path):
    bad = tmp_path / "x.asf"
    bad.write_text("hello\n")
    with pytest.raises(ParseError, match="line 1"):
        read_asf(bad)
