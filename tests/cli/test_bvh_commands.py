"""The commands on BVH: import-bvh, info, and .bvh wherever an AMC goes, with outputs on the source skeleton.

Bandai-Namco-Research-Motiondataset, Bandai Namco Research Inc., CC BY-NC 4.0.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from mocapdmp.io import read_dataset
from mocapdmp.io.bvh import read_bvh, read_bvh_raw

from ..helpers import DATA
from .helpers import run


def header(path) -> str:
    return path.read_text().split("MOTION")[0]


@pytest.fixture(scope="module")
def dataset(bandai1, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "b.h5"
    r = run("import-bvh", bandai1 / "walk_active_001.bvh", bandai1 / "walk_happy_002.bvh", "--label", "walk", "--out", out)
    assert r.exit_code == 0, r.stderr
    assert "imported walk_active_001: 146 frames at 30 fps" in r.stdout
    r = run("import-bvh", bandai1 / "run_active_001.bvh", "--label", "run", "--out", out)
    assert r.exit_code == 0, r.stderr
    return out


@pytest.fixture(scope="module")
def model(dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("model") / "m.h5"
    r = run("train", dataset, "--model", "dmp", "--out", out)
    assert r.exit_code == 0, r.stderr
    assert "trained dmp on 60 channels" in r.stdout
    return out


def test_info_shows_kind_units_body_root_and_groups(dataset):
    r = run("info", dataset)
    assert r.exit_code == 0, r.stderr
    text = r.stdout
    assert "BVH skeleton 'walk_active_001' with 22 joints, 132 channels" in text
    assert "lengths cm, 0.01 m per unit; Y up; body root Hips" in text
    assert "naming scheme: bandai" in text and "right-leg: UpperLeg_R LowerLeg_R Foot_R Toes_R" in text
    assert "right foot: Foot_R Toes_R Toes_R/end" in text
    info = json.loads(run("info", dataset, "--json").stdout)
    sk = info["skeleton"]
    assert sk["kind"] == "bvh" and sk["joints"] == 22 and sk["body_root"] == "Hips" and sk["up_axis"] == "Y"
    assert sk["naming"]["scheme"] == "bandai" and sk["naming"]["groups"]["head"] == ["Neck", "Head"]


def test_info_on_cmu_shows_its_scheme(tmp_path, tiny_asf, tiny_amc):
    h5 = tmp_path / "t.h5"
    assert run("import-amc", tiny_amc, "--asf", tiny_asf, "--fps", 30, "--out", h5).exit_code == 0
    r = run("info", h5)
    assert "ASF skeleton 'tiny' with" in r.stdout and "naming scheme: cmu-asf" in r.stdout
    assert "left-leg: lfemur ltibia" in r.stdout and "body root root" in r.stdout


def test_import_bvh_fps_override_and_refusals(bandai1, tmp_path):
    out = tmp_path / "x.h5"
    r = run("import-bvh", bandai1 / "run_normal_001.bvh", "--fps", 60, "--out", out)
    assert r.exit_code == 0 and "24 frames at 60 fps" in r.stdout
    assert read_dataset(out).motions[0].fps == 60
    r = run("import-bvh", DATA / "mixamo.bvh", "--out", out)
    assert r.exit_code == 1 and "joints differ" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    bad = tmp_path / "bad.bvh"
    bad.write_text((bandai1 / "run_normal_001.bvh").read_text().replace("Yrotation\n", "Wrotation\n", 1))
    r = run("import-bvh", bad, "--out", tmp_path / "y.h5")
    assert r.exit_code == 1 and f"{bad}, line 5:" in r.stderr and "unknown channel 'Wrotation'" in r.stderr
    assert not (tmp_path / "y.h5").exists()
    r = run("import-bvh", bandai1 / "run_normal_001.bvh", "--length-unit", "furlong", "--out", tmp_path / "z.h5")
    assert r.exit_code == 1 and "unknown length unit 'furlong'" in r.stderr


def test_generate_writes_the_source_hierarchy(model, bandai1, tmp_path):
    out = tmp_path / "walk.bvh"
    r = run("generate", model, "--movement", "walk", "--out", out)
    assert r.exit_code == 0, r.stderr
    assert header(out) == header(bandai1 / "walk_active_001.bvh")
    raw = read_bvh_raw(out)
    assert raw.frame_time == pytest.approx(1 / 30) and raw.joints == read_bvh_raw(bandai1 / "walk_active_001.bvh").joints
    r = run("generate", model, "--movement", "walk", "--out", tmp_path / "walk.amc")
    assert r.exit_code == 1 and "an AMC file needs an ASF skeleton" in r.stderr and "walk.bvh" in r.stderr
    assert not (tmp_path / "walk.amc").exists()
    r = run("interpolate", model, "--from", "walk", "--to", "run", "--out", tmp_path / "w2r.bvh")
    assert r.exit_code == 0, r.stderr
    assert header(tmp_path / "w2r.bvh") == header(out)


def test_train_evaluate_and_reconstruct_straight_from_bvh_files(bandai1, model, tmp_path):
    walk = bandai1 / "walk_happy_002.bvh"
    r = run("evaluate", model, walk, "--label", "walk", "--json")
    assert r.exit_code == 0, r.stderr
    scores = json.loads(r.stdout)["motions"]["walk_happy_002"]["rmse_deg"]
    assert "LowerLeg_R.rz" in scores
    out = tmp_path / "rec.bvh"
    r = run("reconstruct", model, walk, "--label", "walk", "--missing", "right-leg", "--frames", "60:", "--method", "nearest",
            "--out", out, "--json")  # fmt: skip
    assert r.exit_code == 0, r.stderr
    rep = json.loads(r.stdout)
    assert len(rep["missing"]) == 24 and rep["mean_rmse_deg"] < 30
    assert header(out) == header(walk)  # the input's own header variant
    src, rec = read_bvh(walk), read_bvh(out)
    leg = [i for i, c in enumerate(src.channels) if c.split(".")[0] in ("UpperLeg_R", "LowerLeg_R", "Foot_R", "Toes_R")]
    other = [i for i in range(src.n_channels) if i not in leg]
    np.testing.assert_allclose(rec.values[:, other], src.values[:, other], atol=1e-6)
    r = run("train", bandai1 / "walk_active_001.bvh", bandai1 / "walk_tired_001.bvh", "--model", "dmp", "--out", tmp_path / "d.h5")
    assert r.exit_code == 0, r.stderr
    r = run("generate", model, "--movement", "walk", "--start-from", walk, "--goal-from", walk, "--out", tmp_path / "g.bvh")
    assert r.exit_code == 0, r.stderr


def test_exports_of_a_bvh_dataset(dataset, tmp_path, bandai1):
    r = run("export-amc", dataset, "--motion", "walk_active_001", "--out", tmp_path / "x.amc")
    assert r.exit_code == 1 and "export-bvh" in r.stderr
    r = run("export-bvh", dataset, "--motion", "walk_happy_002", "--out", tmp_path / "m.bvh", "--scale", "metres")
    assert r.exit_code == 0, r.stderr
    src, out = read_bvh_raw(bandai1 / "walk_happy_002.bvh"), read_bvh_raw(tmp_path / "m.bvh")
    np.testing.assert_allclose(out.offsets, src.offsets * 0.01)
    np.testing.assert_allclose(out.positions()[:, 1:], src.positions()[:, 1:] * 0.01, atol=1e-9)
    r = run("export-bvh", "--from-amc", bandai1 / "run_normal_001.bvh", "--out", tmp_path / "c.bvh")
    assert r.exit_code == 0, r.stderr


def test_render_highlights_a_group_on_bvh(dataset, tmp_path):
    r = run("render", f"{dataset}:walk_active_001", "--highlight", "right-leg", "--out", tmp_path / "r.png")
    assert r.exit_code == 0, r.stderr
    r = run("render", f"{dataset}:walk_active_001", "--highlight", "RightUpLeg", "--out", tmp_path / "s.png")
    assert r.exit_code == 2 or r.exit_code == 1
    assert "UpperLeg_R" in r.stderr


def test_plots_of_a_bvh_model(model, bandai1, tmp_path):
    walk = bandai1 / "walk_happy_002.bvh"
    for kind in ("joints", "reconstruction", "rmse", "forcing", "latent"):
        r = run("plot", kind, model, walk, "--label", "walk", "--out", tmp_path / f"{kind}.png")
        assert r.exit_code == 0, (kind, r.stderr)
    r = run("plot", "joints", model, walk, "--label", "walk", "--channel", "UpperLeg_R.vx", "--out", tmp_path / "x.png")
    assert r.exit_code == 1 and "LowerLeg_R.ry" in r.stderr  # the valid channels are the skeleton's
