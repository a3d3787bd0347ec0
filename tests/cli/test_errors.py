"""Every failure of a command is one line on stderr and an exit code, never a traceback."""

from __future__ import annotations

import errno

import pytest

import mocapdmp.services as services

from .helpers import run


@pytest.mark.parametrize(
    ("exc", "line"),
    [
        (ValueError("boom"), "error: unexpected ValueError: boom (a bug in mocapdmp: please report it"),
        (KeyError("x"), "error: unexpected KeyError: 'x' (a bug in mocapdmp"),
        (OSError(errno.ENOSPC, "No space left on device", "/data/d.h5"), "error: /data/d.h5: No space left on device"),
        (MemoryError(), "error: not enough memory for this input"),
        (RecursionError("maximum recursion depth exceeded"), "error: unexpected RecursionError: maximum recursion"),
    ],
)
def test_unexpected_errors_are_one_line(monkeypatch, tiny_asf, tiny_amc, tmp_path, exc, line):
    def broken(*args, **kwargs):
        raise exc

    monkeypatch.setattr(services, "import_amc", broken)
    r = run("import-amc", tiny_amc, "--asf", tiny_asf, "--fps", 30, "--out", tmp_path / "d.h5")
    assert r.exit_code == 1
    assert r.stderr.startswith(line) and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "d.h5").exists()


def test_debug_shows_the_traceback(monkeypatch, tiny_asf, tiny_amc, tmp_path):
    def broken(*args, **kwargs):
        raise ValueError("boom")

    monkeypatch.setattr(services, "import_amc", broken)
    monkeypatch.setenv("MOCAPDMP_DEBUG", "1")
    r = run("import-amc", tiny_amc, "--asf", tiny_asf, "--fps", 30, "--out", tmp_path / "d.h5")
    assert r.exit_code == 1 and "Traceback" in r.stderr and r.stderr.rstrip().endswith("MOCAPDMP_DEBUG=1 shows the traceback)")


def test_multi_line_messages_become_one_line(monkeypatch, tiny_asf, tiny_amc, tmp_path):
    from mocapdmp.core import DataError

    def broken(*args, **kwargs):
        raise DataError("first\nsecond\r\nthird")

    monkeypatch.setattr(services, "import_amc", broken)
    r = run("import-amc", tiny_amc, "--asf", tiny_asf, "--fps", 30, "--out", tmp_path / "d.h5")
    assert r.exit_code == 1 and r.stderr == "error: first second third\n"


@pytest.mark.parametrize(
    ("args", "text"),
    [
        (["import-amc", "{amc}", "--asf", "{asf}", "--fps", 30, "--out", "{tmp}/no/such/d.h5"], "does not exist"),
        (["import-amc", "{amc}", "--asf", "{asf}", "--fps", 30, "--out", "{tmp}"], "is a folder"),
        (["import-amc", "{tmp}", "--asf", "{asf}", "--fps", 30, "--out", "{tmp}/d.h5"], "is a folder, expected a file"),
        (["import-amc", "{amc}", "--asf", "{amc}", "--fps", 30, "--out", "{tmp}/d.h5"], "not an ASF file"),
        (["info", "{amc}"], "not an HDF5 file"),
        (["info", "{tmp}"], "is a folder"),
        (["export-amc", "{amc}", "--out", "{tmp}/x.amc"], "not an HDF5 file"),
        (["export-bvh", "--from-amc", "{amc}", "--asf", "{asf}", "--fps", 30, "--out", "{tmp}/no/x.bvh"], "does not exist"),
    ],
)
def test_bad_paths_are_one_line(tiny_asf, tiny_amc, tmp_path, args, text):
    argv = [str(a).format(amc=tiny_amc, asf=tiny_asf, tmp=tmp_path) for a in args]
    r = run(*argv)
    assert r.exit_code == 1 and r.stderr.count("\n") == 1 and text in r.stderr and "Traceback" not in r.stderr, r.stderr
