"""A full disk (issue 27): one line and exit 1, every old file as it was, no temporary file left.

HDF5 crashed the process (exit 139, a segmentation fault when h5py released
its handles) when ``train`` or ``generate`` wrote to a full filesystem. The
tests write to a small tmpfs mounted for the test, which needs root (the
suite runs as root in CI, on the machine it runs on here): without root,
or where mounting is not permitted, they are skipped and say why.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from mocapdmp.core import MocapDmpError
from mocapdmp.io import add_motions, atomic_write_bytes, read_amc
from mocapdmp.io import atomic as atomic_module
from mocapdmp.io.atomic import MIN_FREE_BYTES

from ..cli.helpers import run


def mount_tmpfs(folder: Path, size: str) -> None:
    if os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs needs root; the suite runs as root in CI")
    folder.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"mounting a tmpfs is not permitted here ({done.stderr.strip()[:80]})")


@pytest.fixture()
def small_disk(tmp_path: Path) -> Iterator[Path]:
    """A 2 MiB tmpfs, unmounted after the test."""
    folder = tmp_path / "full"
    mount_tmpfs(folder, "2m")
    try:
        yield folder
    finally:
        subprocess.run(["umount", "-l", str(folder)], check=False)


def fill(folder: Path, leave: int) -> Path:
    """Fill ``folder`` but ``leave`` bytes (about: tmpfs counts whole pages)."""
    filler = folder / "filler"
    free = shutil.disk_usage(folder).free
    filler.write_bytes(b"\0" * max(0, free - leave))
    return filler


def contents(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def one_line(r) -> None:  # type: ignore[no-untyped-def]
    assert r.exit_code == 1 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
    assert "bug in mocapdmp" not in r.stderr, r.stderr


@pytest.fixture()
def big_motion(tiny_skeleton, tiny_amc):
    """A motion of 20,000 frames (1.6 MB of values): more than is left on the small disk."""
    m = read_amc(tiny_amc, tiny_skeleton, fps=30, label="walk")
    return m.replace(values=np.tile(m.values, (20_000 // m.n_frames + 1, 1))[:20_000], name="big")


def test_a_full_disk_is_refused_before_the_work(small_disk, cmu35, tmp_path):
    """``train --out full/m.h5`` on a full disk: refused before training, in one line, the folder as it was."""
    fill(small_disk, leave=64 << 10)
    before = contents(small_disk)
    r = run("train", cmu35 / "30fps" / "35_17.amc", "--asf", cmu35 / "35.asf", "--fps", 30, "--label", "run", "--model", "dmp",
            "--basis", 5, "--out", small_disk / "m.h5")  # fmt: skip
    one_line(r)
    assert "no space to write" in r.stderr and "at least 1.0 MiB needed" in r.stderr
    assert contents(small_disk) == before


def test_a_file_larger_than_the_space_left_is_refused(small_disk, big_motion, motion_file):
    """The whole file is built in memory first, so its size is known before a byte of it is written."""
    old = small_disk / "d.h5"
    shutil.copy(motion_file, old)
    fill(small_disk, leave=MIN_FREE_BYTES + (200 << 10))
    before = contents(small_disk)
    with pytest.raises(MocapDmpError, match=r"not enough space: the file takes 1\.\d MiB, .* free; nothing was changed"):
        add_motions(old, [big_motion])
    r = run("export-amc", old, "--motion", "tiny", "--out", small_disk / "x.amc")
    assert r.exit_code == 0  # a small file still fits
    (small_disk / "x.amc").unlink()
    assert contents(small_disk) == before


def test_a_disk_that_fills_while_the_file_is_written(small_disk, big_motion, motion_file, monkeypatch, cmu35, tmp_path):
    """The space check passes (another writer takes the space meanwhile): the write fails with ENOSPC, caught."""
    old = small_disk / "d.h5"
    shutil.copy(motion_file, old)
    fill(small_disk, leave=MIN_FREE_BYTES + (200 << 10))
    before = contents(small_disk)
    monkeypatch.setattr(atomic_module, "free_bytes", lambda folder: 1 << 40)  # the checks see plenty of space
    with pytest.raises(MocapDmpError, match="cannot write: No space left on device \\(nothing was changed\\)"):
        add_motions(old, [big_motion])
    with pytest.raises(MocapDmpError, match="No space left on device"):
        atomic_write_bytes(small_disk / "x.amc", b"x" * (2 << 20))
    assert contents(small_disk) == before
    # the two commands of the issue: a checkpoint, and generate's HDF5 output
    model = tmp_path / "m.h5"
    assert run("train", cmu35 / "30fps" / "35_17.amc", "--asf", cmu35 / "35.asf", "--fps", 30, "--label", "run", "--model", "dmp",
               "--basis", 40, "--out", model).exit_code == 0  # fmt: skip
    (small_disk / "filler").unlink()
    fill(small_disk, leave=8 << 10)
    before = contents(small_disk)
    one_line(r := run("train", cmu35 / "30fps" / "35_17.amc", "--asf", cmu35 / "35.asf", "--fps", 30, "--label", "run", "--model", "dmp",
                      "--basis", 40, "--out", small_disk / "m.h5"))  # fmt: skip
    assert "No space left on device" in r.stderr
    one_line(r := run("generate", model, "--out", small_disk / "g.h5"))
    assert "No space left on device" in r.stderr
    assert contents(small_disk) == before


@pytest.fixture()
def motion_file(tiny_skeleton, tiny_amc, tmp_path) -> Path:
    return add_motions(tmp_path / "d.h5", [read_amc(tiny_amc, tiny_skeleton, fps=30, label="walk")])
