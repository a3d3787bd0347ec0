from __future__ import annotations

import json
from pathlib import Path

import pytest

from mocapdmp import __version__

from ..helpers import DATA
from .helpers import run


def test_version():
    r = run("--version")
    assert r.exit_code == 0 and r.stdout.strip() == f"mocapdmp {__version__}"


def test_import_info_export_cmu(cmu35, tmp_path: Path):
    h5 = tmp_path / "walk.h5"
    r = run("import-amc", cmu35 / "35_01.amc", "--asf", cmu35 / "35.asf", "--fps", 120, "--label", "walk", "--out", h5)
    assert r.exit_code == 0, r.stderr
    assert "358 frames at 120 fps" in r.stdout
    files = sorted((cmu35 / "30fps").glob("35_1[7-9].amc"))
    r = run("import-amc", *files, "--asf", cmu35 / "35.asf", "--fps", 30, "--label", "run", "--out", h5)
    assert r.exit_code == 0, r.stderr
    info = json.loads(run("info", h5, "--json").stdout)
    assert info["format"] == "mocapdmp.dataset" and info["schema_version"] == 2
    by_name = {m["name"]: m for m in info["motions"]}
    assert by_name["35_01"] == {**by_name["35_01"], "frames": 358, "fps": 120.0, "label": "walk", "channels": 62}
    assert by_name["35_17"]["fps"] == 30.0 and by_name["35_17"]["label"] == "run"
    assert info["labels"] == ["walk", "run"] and len(info["channels"]) == 62
    human = run("info", h5)
    assert human.exit_code == 0 and "35_19" in human.stdout

    amc, asf = tmp_path / "out.amc", tmp_path / "out.asf"
    r = run("export-amc", h5, "--motion", "35_01", "--out", amc, "--asf-out", asf)
    assert r.exit_code == 0, r.stderr
    assert asf.read_bytes() == (cmu35 / "35.asf").read_bytes()
    # the exported AMC re-imports to the same numbers
    h5b = tmp_path / "again.h5"
    assert run("import-amc", amc, "--asf", asf, "--fps", 120, "--out", h5b).exit_code == 0
    from mocapdmp.io import read_dataset

    import numpy as np

    np.testing.assert_array_equal(read_dataset(h5b).motion("out").values, read_dataset(h5).motion("35_01").values)


def test_export_needs_motion_name_when_several(cmu35, tmp_path):
    h5 = tmp_path / "d.h5"
    files = sorted((cmu35 / "30fps").glob("35_0[1-2].amc"))
    run("import-amc", *files, "--asf", cmu35 / "35.asf", "--fps", 30, "--out", h5)
    r = run("export-amc", h5, "--out", tmp_path / "x.amc")
    assert r.exit_code == 1 and "choose one with --motion" in r.stderr
    r = run("export-amc", h5, "--motion", "35_99", "--out", tmp_path / "x.amc")
    assert r.exit_code == 1 and "unknown motion '35_99'" in r.stderr and "35_02" in r.stderr
    assert not (tmp_path / "x.amc").exists()


def test_export_never_overwrites_without_force(tiny_asf, tiny_amc, tmp_path):
    h5 = tmp_path / "d.h5"
    run("import-amc", tiny_amc, "--asf", tiny_asf, "--fps", 30, "--out", h5)
    out = tmp_path / "o.amc"
    out.write_text("mine")
    r = run("export-amc", h5, "--out", out)
    assert r.exit_code == 1 and "--force" in r.stderr and out.read_text() == "mine"
    assert run("export-amc", h5, "--out", out, "--force").exit_code == 0
    assert out.read_text().startswith("# AMC written by mocapdmp")


@pytest.mark.parametrize(
    ("name", "line", "text"),
    [
        ("truncated.amc", 14, "lacks bone ltibia"),
        ("missing_bone.amc", 11, "lacks bone ltibia"),
        ("bad_number.amc", 10, "got 'abc'"),
        ("foreign_bone.amc", 11, "not in the skeleton"),
        ("empty.amc", 1, "empty file"),
        ("binary.amc", 1, "binary data"),
    ],
)
def test_malformed_input_one_line_exit_1_nothing_written(tiny_asf, tiny_amc, tmp_path, name, line, text):
    h5 = tmp_path / "d.h5"
    # a new file: nothing appears
    r = run("import-amc", DATA / name, "--asf", tiny_asf, "--fps", 30, "--out", h5)
    assert r.exit_code == 1
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert f"{DATA / name}, line {line}: " in r.stderr and text in r.stderr
    assert not h5.exists()
    # an existing file: it is left exactly as it was
    run("import-amc", tiny_amc, "--asf", tiny_asf, "--fps", 30, "--out", h5)
    before = h5.read_bytes()
    r = run("import-amc", tiny_amc, DATA / name, "--asf", tiny_asf, "--fps", 30, "--out", h5, "--name", "a", "--name", "b")
    assert r.exit_code == 1 and h5.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.h5"]


def test_usage_errors_exit_2(tiny_asf, tiny_amc, tmp_path):
    assert run("import-amc", tiny_amc, "--asf", tiny_asf, "--out", tmp_path / "d.h5").exit_code == 2  # no --fps
    assert run("import-amc", tiny_amc, "--asf", tiny_asf, "--fps", 0, "--out", tmp_path / "d.h5").exit_code == 2
    assert run("no-such-command").exit_code == 2
    assert not (tmp_path / "d.h5").exists()


def test_missing_files_are_user_errors(tiny_asf, tmp_path):
    r = run("import-amc", tmp_path / "nope.amc", "--asf", tiny_asf, "--fps", 30, "--out", tmp_path / "d.h5")
    assert r.exit_code == 1 and "nope.amc: no such file" in r.stderr
    r = run("info", tmp_path / "nope.h5")
    assert r.exit_code == 1 and "no such file" in r.stderr
