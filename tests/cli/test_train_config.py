"""The train command's options, configuration files and overrides all come from TrainConfig."""

from __future__ import annotations

import re

import pytest

from mocapdmp.models import TrainConfig

from .helpers import run


@pytest.fixture()
def walk(cmu35):
    return cmu35 / "30fps" / "35_03.amc", cmu35 / "35.asf"


def train(walk, out, *args):  # type: ignore[no-untyped-def]
    amc, asf = walk
    return run("train", amc, "--asf", asf, "--fps", 30, "--label", "walk", *args, "--out", out)


def stored(path) -> TrainConfig:  # type: ignore[no-untyped-def]
    from mocapdmp.services.models import training_config

    return training_config(path)


def test_every_setting_is_an_option_with_its_default_and_file_key():
    text = run("train", "--help").stdout
    for s in TrainConfig.settings():
        assert s.cli in text, s.name
        assert s.dotted in text, s.name  # the key a --config file uses
    assert "[default: 3000; in a --config file: training.steps]" in text
    assert "[default: auto; in a --config file: dmp.type]" in text
    assert "--rhythmic" in text  # the older name of --dmp rhythmic


def test_options_file_and_overrides_in_order_of_precedence(walk, tmp_path):
    cfg = tmp_path / "train.toml"
    cfg.write_text('[model]\nkind = "dmp"\n[dmp]\nbasis = 12\nrhythmic = true\n[data]\nchannels = ["right-leg"]\n')
    out = tmp_path / "a.h5"
    # the file over the defaults, an option over the file, --set over both
    r = train(walk, out, "--config", cfg, "--basis", 14, "--set", "dmp.rhythmic=false")
    assert r.exit_code == 0, r.stderr
    c = stored(out)
    # dmp.rhythmic is the older name of dmp.type: true is rhythmic, false discrete
    assert (c.model, c.n_bases, c.dmp_type, c.channels) == ("dmp", 14, "discrete", ("right-leg",))
    assert c == TrainConfig(model="dmp", n_bases=14, channels=("right-leg",), dmp_type="discrete")


def test_info_config_is_a_config_file_that_reproduces_the_checkpoint(walk, tmp_path):
    first = tmp_path / "first.h5"
    assert train(walk, first, "--model", "dmp", "--basis", 9, "--channels", "right-leg,lfemur", "--rhythmic").exit_code == 0
    r = run("info", first, "--config")
    assert r.exit_code == 0, r.stderr
    assert "[dmp]\ntype = \"rhythmic\"\nbasis = 9\n" in r.stdout
    cfg = tmp_path / "again.toml"
    cfg.write_text(r.stdout)
    again = tmp_path / "again.h5"
    assert train(walk, again, "--config", cfg).exit_code == 0
    assert stored(again) == stored(first)


def test_bad_settings_are_one_line(walk, tmp_path):
    cases = [
        (["--set", "dmp.bases=3"], 1, "unknown setting (--set) 'dmp.bases'; valid: model.kind"),
        (["--set", "dmp.basis=many"], 2, "--set dmp.basis: expected a whole number, got 'many'"),
        (["--set", "basis"], 2, "--set 'basis': expected KEY=VALUE"),
        (["--layers", "6,x"], 2, "--layers: expected a whole number, got 'x'"),
        (["--model", "magic"], 1, "unknown model 'magic'; valid: aedmp"),
    ]
    for args, code, text in cases:
        r = train(walk, tmp_path / "bad.h5", *args)
        assert r.exit_code == code, (args, r.stderr)
        assert text in r.stderr.replace("\n", " "), (args, r.stderr)
    bad = tmp_path / "bad.toml"
    bad.write_text("[dmp\nbasis = 3\n")
    r = train(walk, tmp_path / "bad.h5", "--config", bad)
    assert r.exit_code == 1 and "not a valid TOML file" in r.stderr and r.stderr.count("\n") == 1
    bad.write_text('[dmp]\nbasis = "many"\n')
    r = train(walk, tmp_path / "bad.h5", "--config", bad)
    assert r.exit_code == 1 and f"{bad}: dmp.basis: expected a whole number" in r.stderr
    assert not (tmp_path / "bad.h5").exists()


def test_help_shows_metavars_not_python_types():
    from mocapdmp.cli import app
    import typer.main

    commands = typer.main.get_command(app).commands  # type: ignore[attr-defined]
    assert len(commands) >= 13
    for name in commands:
        text = run(name, "--help").stdout
        assert not re.search(r"<(bool|str|int|float|path|list\[\w+\])[^>]*>", text), (name, text)
        assert "{" not in text.split("\n")[1], (name, text)  # the usage line: FILES..., not {files}...
        assert not re.search(r"\w \.(\s|$)", text), (name, text)  # no "Training steps ." (a default eaten as markup)
