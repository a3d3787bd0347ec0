"""The reconstruct service and command."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mocapdmp.core import ConfigError, DataError, SkeletonMismatchError, UnknownNameError
from mocapdmp.models import TrainConfig
from mocapdmp.services import save_model, train
from mocapdmp.services.reconstruct import METHODS, reconstruct

from ..cli.helpers import run


@pytest.fixture(scope="module")
def clip(walk_120):
    return walk_120.frames(0, 160)


@pytest.fixture(scope="module")
def dae(clip):
    return train([clip], TrainConfig(layers=(16, 4), latent=4, steps=150, n_bases=12, noise="limbs", noise_level=0.5))


@pytest.mark.parametrize("method", list(METHODS))
def test_observed_unchanged_missing_filled(dae, clip, method):
    r = reconstruct(dae, clip, missing=["right-leg"], frames="60:120", method=method)
    out, before = r.motion.values, clip.values
    leg = [clip.channels.index(c) for c in r.missing]
    mask = np.ones_like(before, dtype=bool)
    mask[60:120, leg] = False
    np.testing.assert_array_equal(out[mask], before[mask])  # bit for bit
    assert np.isfinite(out).all() and r.motion.is_complete
    assert r.n_filled == 60 * 7 and len(r.rmse_deg) == 7
    errs = out[60:120][:, leg] - before[60:120][:, leg]
    assert r.mean_rmse_deg == pytest.approx(float(np.sqrt(np.mean(errs**2))))


def test_error_report_on_a_known_case(dae, clip):
    # the mean baseline fills with the training mean: its error is known in closed form
    r = reconstruct(dae, clip, missing=["rtibia.rx"], method="mean")
    col = clip.column("rtibia.rx")
    expected = float(np.sqrt(np.mean((dae.training_frames[:, dae.channels.index("rtibia.rx")].mean() - col) ** 2)))
    assert r.rmse_deg == {"rtibia.rx": pytest.approx(expected)}
    assert r.frames == (0, 160)


def test_nan_gaps_are_found_and_filled(dae, clip):
    v = clip.values.copy()
    v[30:45, clip.channels.index("lfemur.rx")] = np.nan
    v[100, clip.channels.index("head.ry")] = np.nan
    r = reconstruct(dae, clip.replace(values=v))
    assert r.n_filled == 16 and np.isfinite(r.motion.values).all()
    assert r.rmse_deg is None and r.missing == ()
    ok = np.isfinite(v)
    np.testing.assert_array_equal(r.motion.values[ok], v[ok])


def test_latent_beats_the_mean_on_a_walk_it_never_saw(cmu35_30fps):
    model = train([cmu35_30fps[n] for n in (1, 2, 3, 4)],
                  TrainConfig(layers=(16, 4), latent=4, steps=300, n_bases=12, noise="limbs", noise_level=0.5))  # fmt: skip
    unseen = cmu35_30fps[7]
    for missing in (["rtibia"], ["right-leg"]):
        errors = {m: reconstruct(model, unseen, missing=missing, frames="30:", method=m).mean_rmse_deg
                  for m in ("latent", "mean")}  # fmt: skip
        assert errors["latent"] < errors["mean"], (missing, errors)


def test_other_frame_rate_is_resampled(dae, clip):
    half = clip.resample(fps=60)
    r = reconstruct(dae, half, missing=["rtibia"], method="nearest")
    assert any("resampled" in n for n in r.notes)
    assert r.motion.n_frames == half.n_frames and r.motion.fps == 60


def test_bad_inputs(dae, clip, tiny_skeleton, tiny_amc):
    from mocapdmp.io import read_amc

    with pytest.raises(UnknownNameError, match="right-forearm"):
        reconstruct(dae, clip, missing=["right-elbow"])
    with pytest.raises(SkeletonMismatchError):
        reconstruct(dae, read_amc(tiny_amc, tiny_skeleton, fps=120), missing=["ltibia"])
    with pytest.raises(DataError, match="every modelled value"):
        reconstruct(dae, clip, missing=[b for b in clip.skeleton.bone_names if clip.skeleton.dof_of(b)] + ["root"])
    with pytest.raises(ConfigError, match="0 <= A < B <= 160"):
        reconstruct(dae, clip, missing=["rtibia"], frames="100:300")
    with pytest.raises(UnknownNameError, match="latent, dae, nearest"):
        reconstruct(dae, clip, missing=["rtibia"], method="magic")
    dmp_model = train([clip], TrainConfig(model="dmp", n_bases=10))
    with pytest.raises(ConfigError, match="dae needs an autoencoder"):
        reconstruct(dmp_model, clip, missing=["rtibia"], method="dae")
    assert np.isfinite(reconstruct(dmp_model, clip, missing=["rtibia"], method="latent").motion.values).all()


def test_cli(dae, clip, cmu35, tmp_path):
    model = save_model(dae, tmp_path / "dae.h5")
    amc, asf = cmu35 / "35_01.amc", cmu35 / "35.asf"
    out = tmp_path / "rec.amc"
    r = run("reconstruct", model, amc, "--asf", asf, "--fps", 120, "--missing", "rtibia", "--missing", "rfoot",
            "--frames", "200:300", "--method", "nearest", "--out", out, "--json")  # fmt: skip
    assert r.exit_code == 0, r.stderr
    got = json.loads(r.stdout)
    assert got["missing"] == ["rtibia.rx", "rfoot.rx", "rfoot.rz"] and got["frames"] == [200, 300]
    assert set(got["rmse_deg"]) == set(got["missing"]) and got["mean_rmse_deg"] > 0
    from mocapdmp.io import read_amc, read_asf

    back = read_amc(out, read_asf(asf), fps=120)
    assert back.n_frames == 358
    h5 = tmp_path / "d.h5"
    run("import-amc", amc, "--asf", asf, "--fps", 120, "--out", h5)
    r = run("reconstruct", model, f"{h5}:35_01", "--missing", "right-leg", "--out", tmp_path / "r.h5")
    assert r.exit_code == 0, r.stderr
    assert "RMS error over all missing angles" in r.stdout
    # errors: one line, exit 1, nothing written
    for args, text in [
        (["--missing", "knee"], "unknown bone, channel or group 'knee'"),
        (["--missing", "rtibia", "--frames", "10"], "expected A:B"),
        (["--missing", "rtibia", "--method", "guess"], "valid: latent, dae"),
    ]:
        bad = tmp_path / "bad.amc"
        r = run("reconstruct", model, amc, "--asf", asf, "--fps", 120, *args, "--out", bad)
        assert r.exit_code == 1 and text in r.stderr and r.stderr.count("\n") == 1, r.stderr
        assert not bad.exists()


@pytest.fixture(scope="module")
def walk_model(cmu35, tmp_path_factory):
    """A DMP model of walk 35_02 (30 fps), as the command line trains it."""
    path = tmp_path_factory.mktemp("walk") / "walk.h5"
    r = run("train", cmu35 / "30fps" / "35_02.amc", "--asf", cmu35 / "35.asf", "--fps", 30, "--label", "walk",
            "--model", "dmp", "--basis", 8, "--out", path)  # fmt: skip
    assert r.exit_code == 0, r.stderr
    return path


def test_cli_refuses_method_options_out_of_range(walk_model, cmu35, tmp_path):
    amc, asf = cmu35 / "30fps" / "35_03.amc", cmu35 / "35.asf"
    out = tmp_path / "r.h5"
    for method, option, text in [
        ("latent", "prior=-1", "option of method latent prior: expected a finite number >= 0, got -1.0"),
        ("latent", "iterations=0", "option of method latent iterations: expected a whole number >= 1, got 0"),
        ("latent", "residual_ridge=nan", "option of method latent residual_ridge: expected a finite number >= 0, got nan"),
        ("pca", "variance=0", "option of method pca variance: expected a finite number > 0 and <= 1, got 0.0"),
        ("pca", "variance=1.5", "option of method pca variance: expected a finite number > 0 and <= 1, got 1.5"),
    ]:
        r = run("reconstruct", walk_model, amc, "--asf", asf, "--fps", 30, "--missing", "rtibia", "--method", method,
                "--option", option, "--out", out)  # fmt: skip
        # as every other bad --option value: one line, exit 1, nothing written
        assert r.exit_code == 1 and r.stderr == f"error: {text}\n", r.stderr
        assert not out.exists()
    # the ends of the ranges are accepted
    r = run("reconstruct", walk_model, amc, "--asf", asf, "--fps", 30, "--missing", "rtibia", "--method", "pca",
            "--option", "variance=1", "--out", out, "--json")  # fmt: skip
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["method"] == "pca" and out.exists()


def test_cli_reports_root_translation_in_length_units(walk_model, cmu35, tmp_path):
    """``--missing root``: root.TX/TY/TZ are lengths (in the table, the JSON and out of the degree mean)."""
    from mocapdmp.io import read_amc, read_asf, read_dataset

    amc, asf = cmu35 / "30fps" / "35_03.amc", cmu35 / "35.asf"
    args = ("reconstruct", walk_model, amc, "--asf", asf, "--fps", 30, "--label", "walk", "--missing", "root",
            "--missing", "rtibia", "--frames", "20:80")  # fmt: skip
    r = run(*args, "--out", tmp_path / "r.h5", "--json")
    assert r.exit_code == 0, r.stderr
    got = json.loads(r.stdout)
    lengths, angles = ["root.TX", "root.TY", "root.TZ"], ["root.RX", "root.RY", "root.RZ", "rtibia.rx"]
    assert got["missing"] == lengths + angles
    assert list(got["rmse_length"]) == lengths and list(got["rmse_deg"]) == angles
    # the errors as the output file has them: the degree mean is over the angles alone
    truth = read_amc(amc, read_asf(asf), fps=30)
    back = read_dataset(tmp_path / "r.h5").motions[0]
    err = {c: back.values[20:80, back.channels.index(c)] - truth.values[20:80, truth.channels.index(c)] for c in got["missing"]}
    for c in got["missing"]:
        table = got["rmse_length"] if c in lengths else got["rmse_deg"]
        assert table[c] == pytest.approx(float(np.sqrt(np.mean(err[c] ** 2))))
    over_angles = float(np.sqrt(np.mean(np.concatenate([err[c] for c in angles]) ** 2)))
    over_all = float(np.sqrt(np.mean(np.concatenate([err[c] for c in got["missing"]]) ** 2)))
    assert got["mean_rmse_deg"] == pytest.approx(over_angles)
    assert abs(over_all - over_angles) > 0.01  # the translations would change the mean: they are left out
    # the table says so, row by row
    r = run(*args, "--out", tmp_path / "t.h5")
    assert r.exit_code == 0, r.stderr
    rows = {line.split()[1]: line for line in r.stdout.splitlines() if line.startswith("│")}
    for c in lengths:
        assert "skeleton length units" in rows[c] and "degrees" not in rows[c], rows[c]
        assert f"{got['rmse_length'][c]:.3f}" in rows[c]
    for c in angles:
        assert "degrees" in rows[c] and "length" not in rows[c], rows[c]
    assert f"RMS error over all missing angles: {got['mean_rmse_deg']:.3f} degrees" in r.stdout
