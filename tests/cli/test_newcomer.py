"""What a newcomer meets first (issue 26): help at 80 columns, one grammar of options, warnings, messages."""

from __future__ import annotations

import re

import numpy as np
import pytest
import typer.main
from typer.core import TyperOption
from typer.testing import CliRunner

from mocapdmp.cli import app

from .helpers import run


def commands() -> dict[str, object]:
    return typer.main.get_command(app).commands  # type: ignore[attr-defined]


def at_80(*args: object):  # type: ignore[no-untyped-def]
    return CliRunner().invoke(app, [str(a) for a in args], catch_exceptions=False, env={"COLUMNS": "80"})


@pytest.mark.parametrize("page", [[name, "--help"] for name in commands()] + [["--help"], ["train", "--help-all"]])
def test_help_reads_at_80_columns(page):
    """Every help page fits 80 columns whole: no line longer, no option name or description cut short."""
    r = at_80(*page)
    assert r.exit_code == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines and max(len(ln) for ln in lines) <= 80, page
    assert "…" not in r.stdout, [ln for ln in lines if "…" in ln]
    command = commands().get(page[0])
    if command is not None and page[-1] == "--help":
        for p in command.params:  # type: ignore[attr-defined]
            if isinstance(p, TyperOption) and not p.hidden:
                assert re.search(rf"{re.escape(p.opts[0])}(\s|$)", r.stdout), (page, p.opts[0])


def test_train_help_groups_its_options():
    text = at_80("train", "--help").stdout
    for panel in ("Inputs and output", "Settings: files and single keys", "Model", "Training"):
        assert f"─ {panel} ─" in text
    assert len(text.splitlines()) < 100  # it was 396 lines; the long tail is in --help-all
    full = at_80("train", "--help-all").stdout
    for panel in ("Data", "DMP", "Network", "Denoising", "Runtime"):
        assert f"─ {panel} ─" in full
    assert "--no-decoder-norm: off" in full  # a flag's negative, said in its help rather than a column of its own


def test_one_metavar_per_option_name():
    """An option name means one thing with one metavar in every command; --fps is FPS, --frames a count N."""
    seen: dict[str, set[str]] = {}
    for name, command in commands().items():
        for p in command.params:  # type: ignore[attr-defined]
            if isinstance(p, TyperOption) and not p.is_flag and not p.hidden:
                seen.setdefault(p.opts[0], set()).add(str(p.metavar))
    mixed = {k: v for k, v in seen.items() if len(v) > 1 and k not in ("--goal", "--out")}
    assert not mixed, mixed
    assert seen["--fps"] == {"FPS"} and seen["--frames"] == {"N"} and seen["--label"] == {"LABEL"}
    assert seen["--asf"] == {"FILE.asf"} and seen["--out"] == {"FILE", "DIR"}
    assert seen["--span"] == {"A:B"} and seen["--center"] == {"FRAME"}


def test_out_is_required_wherever_a_file_is_written():
    """--out is required by every command that writes a file; the two that fill a folder (demo, fetch-cmu) default it."""
    for name, command in commands().items():
        out = [p for p in command.params if isinstance(p, TyperOption) and "--out" in p.opts]  # type: ignore[attr-defined]
        if not out:
            continue
        (p,) = out
        assert p.required == (p.metavar == "FILE"), (name, p.metavar, p.required)
        assert name in ("demo", "fetch-cmu") or p.required, name


@pytest.mark.parametrize(
    "args",
    [
        ["generate", "M.h5", "--tau", 0, "--out", "x.amc"],
        ["generate", "M.h5", "--cycles", 0, "--out", "x.amc"],
        ["generate", "M.h5", "--frames", 1, "--out", "x.amc"],
        ["interpolate", "M.h5", "--from", "a", "--to", "b", "--eta", 2, "--out", "x.amc"],
        ["interpolate", "M.h5", "--from", "a", "--to", "b", "--steepness", 0, "--out", "x.amc"],
        ["interpolate", "M.h5", "--from", "a", "--to", "b", "--center", -1, "--out", "x.amc"],
        ["interpolate", "M.h5", "--from", "a", "--to", "b", "--center", 999, "--frames", 150, "--out", "x.amc"],
        ["train", "x.h5", "--steps", -1, "--out", "m.h5"],
        ["train", "x.h5", "--set", "dmp.basis=auto-ish", "--out", "m.h5"],
        ["plot", "loss", "M.h5", "--center", -3, "--out", "f.png"],
        ["plot", "loss", "M.h5", "--out", "f.txt"],
        ["render", "M.h5:x", "--view", "top", "--out", "r.gif"],
        ["render", "M.h5:x", "--out", "r.amc"],
        ["generate", "M.h5", "--out", "x.txt"],
        ["evaluate", "M.h5", "D.h5", "--goal", "last"],
        ["export-bvh", "D.h5", "--scale", "huge", "--out", "x.bvh"],
    ],
)
def test_a_value_out_of_range_is_a_usage_error(tmp_path, args):
    """Exit 2 whichever option, before any file is read (M.h5 does not exist)."""
    r = run(*[tmp_path / a if isinstance(a, str) and a.endswith((".h5", ".amc", ".png")) else a for a in args])
    assert r.exit_code == 2, (args, r.stderr)
    assert "Invalid value" in r.stderr and "Traceback" not in r.stderr


def test_reconstruct_takes_a_span_and_its_older_name(cmu35, tmp_path):
    amc, asf = cmu35 / "30fps" / "35_02.amc", cmu35 / "35.asf"
    model = tmp_path / "m.h5"
    assert run("train", amc, "--asf", asf, "--fps", 30, "--label", "walk", "--model", "dmp", "--basis", 8,
               "--out", model).exit_code == 0  # fmt: skip
    common = ["--asf", asf, "--fps", 30, "--label", "walk", "--missing", "rtibia", "--method", "mean", "--json"]
    a = run("reconstruct", model, amc, *common, "--span", "10:40", "--out", tmp_path / "a.h5")
    b = run("reconstruct", model, amc, *common, "--frames", "10:40", "--out", tmp_path / "b.h5")  # the older spelling
    assert a.exit_code == b.exit_code == 0, (a.stderr, b.stderr)
    import json

    ja, jb = json.loads(a.stdout), json.loads(b.stdout)
    assert ja["frames"] == [10, 40] and {**ja, "out": None} == {**jb, "out": None}
    r = run("reconstruct", model, amc, *common, "--span", "10:40", "--frames", "5:9", "--out", tmp_path / "c.h5")
    assert r.exit_code == 2 and "contradicts --span" in r.stderr


def test_a_wrong_frame_rate_is_noted_with_the_plausible_one(cmu35, tmp_path):
    """The published 120 fps walk given --fps 30 walks at quarter speed: the import says so and names 120 fps."""
    asf = cmu35 / "35.asf"
    r = run("import-amc", cmu35 / "35_01.amc", "--asf", asf, "--fps", 30, "--label", "walk", "--out", tmp_path / "a.h5")
    assert r.exit_code == 0, r.stderr
    assert "note: 35_01: at 30 fps its legs repeat every 4.5" in r.stderr and "is it 120 fps?" in r.stderr
    r = run("import-amc", cmu35 / "35_01.amc", "--asf", asf, "--fps", 120, "--label", "walk", "--out", tmp_path / "b.h5")
    assert r.exit_code == 0 and r.stderr == "", r.stderr
    # 30 fps trials given 120: four times too fast; the same check wherever AMC files are read
    r = run("export-bvh", "--from-amc", cmu35 / "30fps" / "35_02.amc", "--asf", asf, "--fps", 120, "--out", tmp_path / "c.bvh")
    assert "note: 35_02: at 120 fps its legs repeat every 0.2" in r.stderr and "is it 30 fps?" in r.stderr


def test_the_rate_check_accepts_every_shared_trial_at_its_own_rate(cmu35, bandai1):
    from mocapdmp.io import read_amc, read_asf
    from mocapdmp.services.dataset import read_bvh_motion
    from mocapdmp.services.inputs import rate_notes
    from mocapdmp.services.synthetic import demo_motion, demo_skeleton

    asf = read_asf(cmu35 / "35.asf")
    motions = [read_amc(p, asf, fps=30) for p in sorted((cmu35 / "30fps").glob("*.amc"))]
    motions += [read_amc(cmu35 / "35_01.amc", asf, fps=120)]
    motions += [read_bvh_motion(p) for p in sorted(bandai1.glob("*.bvh"))]
    motions += [demo_motion(demo_skeleton(), label, k) for label in ("walk", "run") for k in (1, 2)]
    assert {m.name: rate_notes(m) for m in motions if rate_notes(m)} == {}
    # and flags every CMU walk four times too slow or too fast
    walks = [read_amc(cmu35 / "30fps" / f"35_{n:02d}.amc", asf, fps=fps) for n in range(1, 17) for fps in (7.5, 120)]
    assert all(rate_notes(m) for m in walks)


def test_an_import_without_label_says_what_the_movement_is_called(tiny_asf, tiny_amc, tmp_path):
    r = run("import-amc", tiny_amc, "--asf", tiny_asf, "--fps", 30, "--out", tmp_path / "d.h5")
    assert r.exit_code == 0 and "a model trained on them calls their movement 'movement'" in r.stderr, r.stderr
    r = run("import-amc", tiny_amc, "--asf", tiny_asf, "--fps", 30, "--label", "walk", "--out", tmp_path / "e.h5")
    assert r.exit_code == 0 and "movement" not in r.stderr


def test_a_bvh_file_given_to_import_amc_points_at_import_bvh(bandai1, cmu35, tmp_path):
    bvh = bandai1 / "walk_normal_001.bvh"
    r = run("import-amc", bvh, "--asf", cmu35 / "35.asf", "--fps", 30, "--out", tmp_path / "d.h5")
    assert r.exit_code == 1 and f"{bvh} is a BVH file, not AMC: import it with mocapdmp import-bvh" in r.stderr
    renamed = tmp_path / "walk.amc"  # by its content too
    renamed.write_bytes(bvh.read_bytes())
    r = run("import-amc", renamed, "--asf", cmu35 / "35.asf", "--fps", 30, "--out", tmp_path / "d.h5")
    assert r.exit_code == 1 and "import-bvh" in r.stderr and r.stderr.count("\n") == 1
    assert not (tmp_path / "d.h5").exists()


def test_render_names_the_file_it_was_given(cmu35, tmp_path):
    amc = cmu35 / "30fps" / "35_17.amc"
    r = run("render", amc, "--asf", cmu35 / "35.asf", "--fps", 30, "--out", tmp_path / "foo.amc")
    assert r.exit_code == 2 and f"{tmp_path / 'foo.amc'}: expected a file ending in .gif, .mp4, .png" in r.stderr
    assert list(tmp_path.iterdir()) == []
    # and the service, for code that calls it, names the same file (not its temporary one)
    from mocapdmp.core import ConfigError
    from mocapdmp.io import read_amc, read_asf
    from mocapdmp.services.figures import render_to_file

    motion = read_amc(amc, read_asf(cmu35 / "35.asf"), fps=30)
    with pytest.raises(ConfigError, match=re.escape(f"--out {tmp_path / 'foo.amc'}: expected a file ending in")):
        render_to_file(motion, tmp_path / "foo.amc")
    assert list(tmp_path.iterdir()) == []


def test_train_says_one_demo_and_when_it_stops_early(cmu35, tmp_path):
    amc = cmu35 / "30fps" / "35_02.amc"
    common = ["--asf", cmu35 / "35.asf", "--fps", 30, "--label", "walk", "--layers", "12,3", "--latent", 3]
    # a plateau test any loss passes after 3 steps
    plateau = ["--optimizer", "lbfgs", "--plateau", 1000, "--plateau-fraction", 1, "--patience", 3]
    r = run("train", amc, *common, "--steps", 400, *plateau, "--out", tmp_path / "m.h5")
    assert r.exit_code == 0, r.stderr
    assert "walk (1 demo, " in r.stdout and "demos" not in r.stdout
    from mocapdmp.services import load_model

    done = load_model(tmp_path / "m.h5").training.steps_done
    assert done < 400
    assert f"note: training stopped early, after {done} of 400 steps: the loss had stopped improving" in r.stderr


def test_the_demo_report_names_each_figure_once(tmp_path):
    from mocapdmp.services.demo import CAPTIONS, DemoReport

    out = tmp_path / "demo"
    files = [out / "figures" / name for name in CAPTIONS]
    text = DemoReport(out=out, source="test", files=files).to_markdown()
    headings = re.findall(r"^### (.+)$", text, flags=re.M)
    assert len(headings) == len(set(headings)) == len(CAPTIONS)
    assert np.all(["render" not in h or "walk turning into a run" in h for h in headings])


def test_info_at_80_columns_keeps_motion_names_whole(bandai1, tmp_path):
    h5 = tmp_path / "b.h5"
    files = [bandai1 / "walk_childish_001.bvh", bandai1 / "walk_childish_002.bvh"]
    assert run("import-bvh", *files, "--label", "walk", "--out", h5).exit_code == 0
    import os
    import subprocess
    import sys

    # a process of its own, as in a terminal 80 columns wide (the CLI's consoles take the width when first used)
    r = subprocess.run([sys.executable, "-c", "from mocapdmp.cli import main; main()", "info", str(h5)],
                       capture_output=True, text=True, env={**os.environ, "COLUMNS": "80"})  # fmt: skip
    table = [ln for ln in r.stdout.splitlines() if ln[:1] in "┏┃┡│└"]
    assert r.returncode == 0 and table and max(len(ln) for ln in table) <= 80, r.stdout
    for name in ("walk_childish_001", "walk_childish_002"):
        assert re.search(rf"│ {name} +│", r.stdout), r.stdout
