"""evaluate --observe, reconstruct as prediction, generate --sample: through the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mocapdmp.io import read_amc, read_asf
from mocapdmp.services import load_model

from .helpers import run

WALKS = (1, 2, 3, 4, 5)
UNSEEN = 6


@pytest.fixture(scope="module")
def walk_model(cmu35, tmp_path_factory):
    """A per-joint model (--dmp auto: rhythmic for walks) of five walks, and an unseen sixth."""
    folder = tmp_path_factory.mktemp("gen")
    amcs = [cmu35 / "30fps" / f"35_{n:02d}.amc" for n in WALKS]
    model = folder / "walk.h5"
    r = run("train", *amcs, "--asf", cmu35 / "35.asf", "--fps", 30, "--label", "walk", "--model", "dmp", "--out", model)
    assert r.exit_code == 0, r.stderr
    return model, cmu35 / "30fps" / f"35_{UNSEEN:02d}.amc", cmu35 / "35.asf"


def evaluate_json(model, amc, asf, *extra):
    r = run("evaluate", model, amc, "--asf", asf, "--fps", 30, "--label", "walk", "--json", *extra)
    assert r.exit_code == 0, r.stderr
    return json.loads(r.stdout)["motions"][f"35_{UNSEEN:02d}"]


def test_evaluate_observe_scores_the_frames_after_the_observed_ones(walk_model, cmu35):
    model, amc, asf = walk_model
    free = evaluate_json(model, amc, asf)
    seen = evaluate_json(model, amc, asf, "--observe", 10)
    assert free["observed"] == 0 and seen["observed"] == 10
    assert seen["frames"] == free["frames"] == read_amc(amc, read_asf(asf), fps=30).n_frames
    # an unseen walk, from its first state or its first 10 frames: far closer than its 15-25 degree swing
    assert free["mean_rmse_deg"] < 4.0 and seen["mean_rmse_deg"] < 4.0
    human = run("evaluate", model, amc, "--asf", asf, "--fps", 30, "--label", "walk", "--observe", 10)
    assert human.exit_code == 0 and "given the first 10" in human.stdout
    bad = run("evaluate", model, amc, "--asf", asf, "--fps", 30, "--label", "walk", "--observe", 100000)
    assert bad.exit_code == 1 and "observe between 1 and" in bad.stderr and "Traceback" not in bad.stderr


def test_reconstruct_every_channel_missing_from_k_on_is_prediction(walk_model, tmp_path):
    model, amc, asf = walk_model
    out = tmp_path / "pred.amc"
    r = run("reconstruct", model, amc, "--asf", asf, "--fps", 30, "--label", "walk", "--missing", "lowerback",
            "--missing", "left-leg", "--missing", "right-leg", "--frames", "10:", "--out", out, "--json")  # fmt: skip
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["method"] == "latent"  # only some channels missing: the default method
    out2 = tmp_path / "pred2.amc"
    channels = load_model(model).channels  # every modelled channel
    r = run("reconstruct", model, amc, "--asf", asf, "--fps", 30, "--label", "walk", "--missing", ",".join(channels), "--frames", "10:",
            "--out", out2, "--json")  # fmt: skip
    assert r.exit_code == 0, r.stderr
    result = json.loads(r.stdout)
    assert result["method"] == "predict"
    truth = read_amc(amc, read_asf(asf), fps=30)
    got = read_amc(out2, read_asf(asf), fps=30)
    np.testing.assert_allclose(got.values[:10], truth.values[:10], atol=1e-4)  # the observed frames as they came in


def test_generate_sample_writes_numbered_variants_and_refuses_to_overwrite(walk_model, tmp_path, cmu35):
    model, _, asf = walk_model
    out = tmp_path / "var.amc"
    r = run("generate", model, "--sample", 3, "--seed", 7, "--out", out)
    assert r.exit_code == 0, r.stderr
    assert "sampled 3 variants of walk (seed 7)" in r.stdout and "rejected" in r.stdout
    files = sorted(tmp_path.glob("var_*.amc"))
    assert [f.name for f in files] == ["var_000.amc", "var_001.amc", "var_002.amc"]
    sk = read_asf(asf)
    motions = [read_amc(f, sk, fps=30) for f in files]
    assert all(np.isfinite(m.values).all() and m.n_frames > 30 for m in motions)
    assert not np.allclose(motions[0].values[:30], motions[1].values[:30])  # variants, not copies of one
    before = [f.read_bytes() for f in files]
    again = run("generate", model, "--sample", 3, "--seed", 8, "--out", out)
    assert again.exit_code == 1 and "--force" in again.stderr
    assert [f.read_bytes() for f in files] == before  # nothing was replaced
    same = run("generate", model, "--sample", 3, "--seed", 7, "--out", out, "--force")
    assert same.exit_code == 0 and [f.read_bytes() for f in files] == before  # same seed, same variants
    usage = run("generate", model, "--sample", 2, "--tau", 2, "--out", tmp_path / "x.amc")
    assert usage.exit_code == 2 and "--sample" in usage.stderr
    h5 = tmp_path / "var.h5"
    r = run("generate", model, "--sample", 2, "--out", h5)
    assert r.exit_code == 0, r.stderr
    listing = run("info", h5)
    assert listing.exit_code == 0 and "walk-sample_000" in listing.stdout and "walk-sample_001" in listing.stdout
