"""Shared fixtures: the tiny hand-written files and the real CMU subject-35 and Bandai-Namco data.

The CMU data is read from ``../shared/data/cmu35`` beside the repository
(or from ``$MOCAPDMP_CMU35``), the Bandai-Namco BVH files from
``../shared/data/bandai1`` (or ``$MOCAPDMP_BANDAI1``); neither is ever
copied into the repository. If one is missing, every test that needs it
fails with a clear message: it is not skipped.

Bandai-Namco-Research-Motiondataset, Bandai Namco Research Inc., CC BY-NC 4.0.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# The commands' rich consoles take their width when first made, which may be
# while another test module is collected: the same wide width for all (the
# CLI helpers invoke with COLUMNS=200 too), so that tables do not wrap
# differently with the order tests run in.
os.environ["COLUMNS"] = "200"


def _fair_share_threads() -> None:
    """Under pytest-xdist, each worker (and every command it starts) gets its share of the cores in threads.

    ``-n auto`` starts one worker per core; torch and BLAS would each start
    a thread per core in every worker and in every command a test runs, so
    the workers would oversubscribe the machine (on 2 cores, a model
    command such as ``reconstruct`` ran 4 times slower with 2 threads per
    worker than with 1). Set before torch or numpy is imported; a variable
    already set is kept. Tests of the thread policy set their counts
    themselves.
    """
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "0") or 0)
    if not os.environ.get("PYTEST_XDIST_WORKER") or workers < 1:
        return
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    share = str(max(1, cores // workers))
    for variable in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(variable, share)


_fair_share_threads()


def _compile_the_package() -> None:
    """Byte-compile mocapdmp's sources once, as an installed package has them, for the commands the tests start.

    ``pip install`` byte-compiles a package, but an editable install leaves
    its source tree to Python, and a machine with ``PYTHONDONTWRITEBYTECODE``
    set (CI's) never writes the caches: then every ``mocapdmp`` process the
    suite starts (each command of the documents and examples, the process
    tests) compiled every module it imported again, about 1 s a command on 2
    cores. :mod:`compileall` writes the ``__pycache__`` files (gitignored)
    whatever that variable says, and skips those already up to date.
    """
    import compileall
    import importlib.util

    spec = importlib.util.find_spec("mocapdmp")
    if spec is None or not spec.submodule_search_locations:
        return
    for folder in spec.submodule_search_locations:
        compileall.compile_dir(folder, quiet=2, workers=1)


_compile_the_package()

from .helpers import COLLECTED, DATA, ROOT, RUN_TRIALS, WALK_TRIALS


def _shared_data(env: str, folder: str) -> Path:
    """``$env`` if set, else ``../shared/data/<folder>`` beside the repository."""
    value = os.environ.get(env)
    return Path(value) if value else ROOT.parent / "shared" / "data" / folder


def _cmu35_dir() -> Path:
    return _shared_data("MOCAPDMP_CMU35", "cmu35")


@pytest.fixture(scope="session")
def cmu35() -> Path:
    """The folder of CMU subject-35 files (35.asf, 35_01.amc, 30fps/)."""
    path = _cmu35_dir()
    needed = [path / "35.asf", path / "35_01.amc", path / "30fps"]
    missing = [str(p) for p in needed if not p.exists()]
    if missing:
        pytest.fail(
            f"the CMU subject-35 test data is missing ({', '.join(missing)}); "
            "the suite expects ../shared/data/cmu35 beside the repository "
            "(or set MOCAPDMP_CMU35 to its folder)",
            pytrace=False,
        )
    return path


BANDAI1_FILES = 18


@pytest.fixture(scope="session")
def bandai1() -> Path:
    """The folder of the 18 Bandai-Namco BVH walks and runs (walk_<style>_00N.bvh, run_<style>_001.bvh)."""
    path = _shared_data("MOCAPDMP_BANDAI1", "bandai1")
    found = sorted(path.glob("*.bvh")) if path.is_dir() else []
    if len(found) != BANDAI1_FILES:
        pytest.fail(
            f"the Bandai-Namco test data is missing or incomplete ({path}: {len(found)} of {BANDAI1_FILES} "
            "BVH files); the suite expects ../shared/data/bandai1 beside the repository "
            "(or set MOCAPDMP_BANDAI1 to its folder)",
            pytrace=False,
        )
    return path


@pytest.fixture(scope="session")
def warm_mocapdmp():  # type: ignore[no-untyped-def]
    """How the document and example tests start their commands (a :class:`tests.forkserver.Commands`).

    tests/forkserver.py: in forks of one warm process per test worker; where
    there is no ``fork`` (Windows), as real processes.
    """
    import socket
    import tempfile

    from . import forkserver

    if not (hasattr(os, "fork") and hasattr(socket, "send_fds")):
        yield forkserver.Commands()
        return
    with tempfile.TemporaryDirectory(prefix="mocapdmp-fs-") as folder:  # short: a socket path has at most 107 bytes
        sock = Path(folder) / "s"
        bin_dir = forkserver.install_client(Path(folder) / "bin")
        with forkserver.serve(sock, dict(os.environ)):
            yield forkserver.Commands(bin_dir, sock)


@pytest.fixture(scope="session")
def cmu35_skeleton(cmu35: Path):  # type: ignore[no-untyped-def]
    from mocapdmp.io import read_asf

    return read_asf(cmu35 / "35.asf")


@pytest.fixture(scope="session")
def walk_120(cmu35: Path, cmu35_skeleton):  # type: ignore[no-untyped-def]
    """35_01 at 120 fps, 358 frames, label walk."""
    from mocapdmp.io import read_amc

    return read_amc(cmu35 / "35_01.amc", cmu35_skeleton, fps=120, label="walk")


@pytest.fixture(scope="session")
def cmu35_30fps(cmu35: Path, cmu35_skeleton):  # type: ignore[no-untyped-def]
    """All 31 trials at 30 fps, labelled walk or run, by trial number."""
    from mocapdmp.io import read_amc

    out = {}
    for n in WALK_TRIALS + RUN_TRIALS:
        label = "walk" if n in WALK_TRIALS else "run"
        out[n] = read_amc(cmu35 / "30fps" / f"35_{n:02d}.amc", cmu35_skeleton, fps=30, label=label)
    return out


@pytest.fixture()
def tiny_asf() -> Path:
    return DATA / "tiny.asf"


@pytest.fixture()
def tiny_amc() -> Path:
    return DATA / "tiny.amc"


@pytest.fixture()
def tiny_skeleton(tiny_asf: Path):  # type: ignore[no-untyped-def]
    from mocapdmp.io import read_asf

    return read_asf(tiny_asf)


def pytest_itemcollected(item: pytest.Item) -> None:
    """Remember every test collected, before any is deselected (test_reliability_doc.py reads it)."""
    item.config.stash.setdefault(COLLECTED, set()).add(item.nodeid)


LONGEST_FIRST = ("tests/test_docs.py::test_every_command_runs",)
"""Tests that take far longer than the rest (every command of a document, in order)."""


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Start the longest tests first, each on its own worker, so that with ``-n auto`` the others fill in around them.

    pytest-xdist's default scheduler (``--dist load``) first hands each
    worker a block of consecutive tests, a quarter of its share
    (``len(items) // workers // 4``, at least 2), then more as workers
    finish. The longest tests go at the start of those blocks, one per
    worker in turn: two at the head of one block would run one after the
    other on one worker while the other worker ran out of tests (on 2
    cores the two document runs did that: 78 s + 67 s on one worker, the
    other idle after 94 s).
    """
    first = [item for item in items if item.nodeid.startswith(LONGEST_FIRST)]
    out = [item for item in items if item not in first]
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "0") or 0)
    if workers < 2 or len(items) < 2 * workers:  # one process, or so few tests that xdist deals them out one by one
        items[:] = first + out
        return
    block = max(2, len(items) // workers // 4)
    places = sorted((block * (i % workers) + i // workers, i) for i in range(len(first)))
    for place, i in places:  # in increasing order, so that each lands where it is put
        out.insert(place, first[i])
    items[:] = out
