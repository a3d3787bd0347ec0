from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from mocapdmp.core import DataError, MocapDmpError, Motion, ParseError, SkeletonMismatchError
from mocapdmp.io import format_amc, parse_amc, read_amc, write_amc

from ..helpers import DATA, all_cmu_amc


def test_tiny_values(tiny_skeleton, tiny_amc):
    m = read_amc(tiny_amc, tiny_skeleton, fps=120)
    assert m.name == "tiny" and m.fps == 120 and m.n_frames == 3
    assert m.channels == tiny_skeleton.channels
    assert m.column("ltibia.rx").tolist() == [25.75, 26.5, 27.25]
    assert m.values[0].tolist() == [1.5, 17.25, -20, 0.5, -8, -7.25, 3.5, 10.125, 34.5, 25.75]
    assert m.source == str(tiny_amc)
    assert m.source_sha256 == hashlib.sha256(tiny_amc.read_bytes()).hexdigest()


def test_source_digest_on_every_path(tiny_skeleton, tmp_path):
    """The SHA-256 is the file's whether the fast path reads it (in several chunks) or the strict one does."""
    frames = "".join(f"{k}\nroot 1 2 3 4 5 6\nlfemur 7 8 9\nltibia 0\n" for k in range(1, 60_001))
    fast = tmp_path / "fast.amc"
    fast.write_text(":FULLY-SPECIFIED\n:DEGREES\n" + frames)
    strict = tmp_path / "strict.amc"
    strict.write_text(":FULLY-SPECIFIED\n:DEGREES\n" + frames.replace("\n2\n", "\n# a comment\n2\n", 1))
    assert fast.stat().st_size > 2 * (1 << 20)
    for path in (fast, strict):
        m = read_amc(path, tiny_skeleton, fps=30)
        assert m.n_frames == 60_000 and m.values[-1].tolist() == [1, 2, 3, 4, 5, 6, 7, 8, 9, 0]
        assert m.source_sha256 == hashlib.sha256(path.read_bytes()).hexdigest()


def test_fast_path_fills_the_densest_file_it_allows(tiny_skeleton, tmp_path):
    """One-character values and frame numbers: the fast path's row bound (from the file size) still holds every frame."""
    text = ":FULLY-SPECIFIED\n:DEGREES\n" + "".join(f"{k % 10}\nroot 1 2 3 4 5 6\nlfemur 7 8 9\nltibia 0\n" for k in range(1, 4))
    path = tmp_path / "dense.amc"
    path.write_text(text)
    m = read_amc(path, tiny_skeleton, fps=30)
    ref = parse_amc(text, tiny_skeleton, fps=30, strict_lines=True)
    np.testing.assert_array_equal(m.values, ref.values)


def test_fps_is_required(tiny_skeleton, tiny_amc):
    with pytest.raises(TypeError):
        read_amc(tiny_amc, tiny_skeleton)  # type: ignore[call-arg]


def test_any_bone_order_crlf_comments_frames_from_any_start(tiny_skeleton, tiny_amc):
    ref = read_amc(tiny_amc, tiny_skeleton, fps=30)
    m = read_amc(DATA / "bones_any_order.amc", tiny_skeleton, fps=30)
    np.testing.assert_array_equal(m.values, ref.values[:2])


def test_radians_converted_to_skeleton_degrees(tiny_skeleton, tiny_amc):
    ref = read_amc(tiny_amc, tiny_skeleton, fps=30)
    m = read_amc(DATA / "radians.amc", tiny_skeleton, fps=30)
    rot = np.array(tiny_skeleton.rotation_mask)
    # translations are untouched; angles were read as radians and converted
    np.testing.assert_array_equal(m.values[:, ~rot], ref.values[:, ~rot])
    np.testing.assert_allclose(m.values[0, 3], math.degrees(0.5))
    assert m.column("ltibia.rx")[0] == pytest.approx(25.75, abs=1e-7)


@pytest.mark.parametrize(
    ("name", "error", "line", "match"),
    [
        ("truncated.amc", ParseError, 14, "frame 3 .* lacks bone ltibia.*truncated"),
        ("missing_bone.amc", ParseError, 11, "frame 2 .* lacks bone ltibia"),
        ("bad_number.amc", ParseError, 10, "expected a number for lfemur.ry, got 'abc'"),
        ("foreign_bone.amc", SkeletonMismatchError, 11, "bone 'rtibia' is not in the skeleton"),
        ("wrong_count.amc", SkeletonMismatchError, 11, "ltibia' has 2 values, expected 1"),
        ("bad_frame_number.amc", ParseError, 12, "frame number 5: expected 3"),
        ("duplicate_bone.amc", ParseError, 12, "'ltibia' appears twice in frame 2"),
        ("empty.amc", ParseError, 1, "empty file"),
        ("binary.amc", ParseError, 1, "binary data"),
    ],
)
def test_malformed_amc(tiny_skeleton, tmp_path: Path, name, error, line, match):
    with pytest.raises(error, match=match) as info:
        read_amc(DATA / name, tiny_skeleton, fps=120)
    assert isinstance(info.value, MocapDmpError)
    assert info.value.line == line
    assert info.value.path == str(DATA / name)
    assert f"{DATA / name}, line {line}: " in str(info.value)


def test_cmu_amc_does_not_match_tiny_skeleton(cmu35, tiny_skeleton):
    with pytest.raises(SkeletonMismatchError, match="line 6: bone 'lowerback'"):
        read_amc(cmu35 / "35_01.amc", tiny_skeleton, fps=120)


def test_spot_values_from_file_text(walk_120):
    m = walk_120
    assert m.values.shape == (358, 62)
    # frame 1 and frame 2 of 35_01.amc, as printed in the file
    assert m.column("root.TX")[0] == 4.40047
    assert m.column("root.RZ")[0] == -7.42612
    assert m.column("rtibia.rx")[0] == 25.6934
    assert m.column("lthumb.rz")[0] == 59.6009
    assert m.column("rclavicle.rz")[0] == 1.78906e-014
    assert m.column("root.TX")[1] == 4.40608
    assert m.column("upperneck.rx")[1] == 19.9238


@pytest.mark.parametrize("index", range(32))
def test_cmu_round_trip_all_files(cmu35, cmu35_skeleton, tmp_path, index):
    path, fps = all_cmu_amc(cmu35)[index]
    m = read_amc(path, cmu35_skeleton, fps=fps)
    # the fast reader and the strict line parser agree exactly
    strict = parse_amc(path.read_bytes(), cmu35_skeleton, fps=fps, strict_lines=True)
    np.testing.assert_array_equal(m.values, strict.values)
    out = write_amc(m, tmp_path / "x.amc")
    again = read_amc(out, cmu35_skeleton, fps=fps)
    # CMU values have at most 6 significant digits: the numbers come back identical
    np.testing.assert_array_equal(again.values, m.values)


def test_writer_format(walk_120, tmp_path):
    text = format_amc(walk_120.frames(0, 2))
    lines = text.splitlines()
    assert lines[0].startswith("# ")
    assert lines[1:4] == [":FULLY-SPECIFIED", ":DEGREES", "1"]
    assert lines[4] == "root 4.40047 17.8934 -21.0986 -0.943965 -8.37963 -7.42612"
    assert lines[5].startswith("lowerback ")
    assert lines[11] == "rclavicle -3.22404e-15 1.78906e-14"
    assert lines[33] == "2"
    assert len(lines) == 4 + 2 * 30 - 1


def test_write_refuses_overwrite(tiny_skeleton, tiny_amc, tmp_path):
    m = read_amc(tiny_amc, tiny_skeleton, fps=30)
    out = tmp_path / "o.amc"
    out.write_text("keep me")
    with pytest.raises(MocapDmpError, match="--force"):
        write_amc(m, out)
    assert out.read_text() == "keep me"
    write_amc(m, out, force=True)
    assert read_amc(out, tiny_skeleton, fps=30).n_frames == 3


def test_write_needs_complete_motion(tiny_skeleton, tiny_amc, tmp_path):
    m = read_amc(tiny_amc, tiny_skeleton, fps=30).select(["ltibia.rx"])
    with pytest.raises(DataError, match="lacks 9 channels"):
        write_amc(m, tmp_path / "o.amc")
    assert not (tmp_path / "o.amc").exists()


def test_nan_survives_as_missing(tiny_skeleton, tiny_amc, tmp_path):
    m = read_amc(tiny_amc, tiny_skeleton, fps=30)
    v = m.values.copy()
    v[1, 9] = np.nan
    out = write_amc(m.replace(values=v), tmp_path / "o.amc")
    back = read_amc(out, tiny_skeleton, fps=30)
    assert np.isnan(back.values[1, 9]) and np.isfinite(np.delete(back.values.ravel(), 19)).all()


def _sig6(x: np.ndarray) -> np.ndarray:
    return np.array([float(f"{v:.6g}") for v in x.ravel()]).reshape(x.shape)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    data=st.data(),
    n_frames=st.integers(1, 6),
)
def test_property_write_read_round_trip(cmu35_skeleton, tmp_path_factory, data, n_frames):
    n = len(cmu35_skeleton.channels)
    values = data.draw(
        arrays(
            np.float64,
            (n_frames, n),
            elements=st.floats(-1e4, 1e4, allow_nan=False, allow_subnormal=False, width=64)
            | st.sampled_from([0.0, -0.0, 1e-15, -3.22404e-15, 359.999999]),
        )
    )
    m = Motion(values=values, channels=cmu35_skeleton.channels, fps=120, skeleton=cmu35_skeleton, name="p")
    path = tmp_path_factory.mktemp("rt") / "p.amc"
    write_amc(m, path, force=True)
    back = read_amc(path, cmu35_skeleton, fps=120)
    # within the 6-significant-digit rounding, and exactly the rounded numbers
    np.testing.assert_allclose(back.values, values, rtol=5e-6, atol=0)
    np.testing.assert_array_equal(back.values, _sig6(values))
