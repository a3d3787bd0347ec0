"""Every command shown in README.md and docs/guide.md runs as written, in order, on the shared CMU and Bandai data.

Each document's ``bash`` and ``python`` blocks run one after another in one
working folder (what a block writes, the next one reads), where ``cmu35``
is the shared subject-35 folder, ``bandai1`` the shared Bandai-Namco BVH
folder, and ``mocapdmp fetch-cmu`` downloads from a local mirror of the
CMU one (``MOCAPDMP_CMU_URL``). The two set-up commands of the
README (``pip install ...``) are CI's own job and are not rerun here.
Trainings are bounded to a few steps (``MOCAPDMP_MAX_STEPS``): this
checks that the commands work as written; how well they train is
benchmarks/' job. The ``mocapdmp`` that bash finds runs each command's
``main()`` in a fork of a warm process that has imported the third-party
libraries once (tests/forkserver.py: most of these commands' time on 2
cores was those imports); the rest of the suite checks the real console
script and real processes.
"""

from __future__ import annotations

import functools
import http.server
import os
import re
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from .helpers import ROOT

DOCUMENTS = ["README.md", "docs/guide.md"]
SETUP_MARKERS = ("<!-- main-command -->", "<!-- test-command -->")


def blocks(path: Path) -> list[tuple[int, str, str]]:
    """``(line, language, code)`` of every bash and python block, without the set-up commands."""
    out = []
    lines = path.read_text().splitlines()
    i = 0
    while i < len(lines):
        m = re.match(r"^```(bash|python)\s*$", lines[i])
        if not m:
            i += 1
            continue
        start = i
        setup = i > 0 and lines[i - 1].strip() in SETUP_MARKERS
        i += 1
        body = []
        while i < len(lines) and not lines[i].startswith("```"):
            body.append(lines[i])
            i += 1
        i += 1
        if m.group(1) == "bash":
            body = [ln for ln in body if not ln.lstrip().startswith("pip install")]
        if not setup and any(ln.strip() and not ln.lstrip().startswith("#") for ln in body):
            out.append((start + 1, m.group(1), "\n".join(body) + "\n"))
    return out


RUN_ELSEWHERE = {"docs/bvh.md": "tests/io/test_bvh.py", "docs/dynamics.md": "tests/dynamics/test_body.py"}
# their snippets read the shared data by its own path


def test_every_document_with_commands_is_run():
    for path in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        name = path.relative_to(ROOT).as_posix()
        if blocks(path):
            assert name in DOCUMENTS or name in RUN_ELSEWHERE, f"{name} has commands no test runs"
    for name, test in RUN_ELSEWHERE.items():
        assert name in (ROOT / test).read_text(), (name, test)


def test_the_documents_have_commands():
    for doc in DOCUMENTS:
        found = blocks(ROOT / doc)
        assert len(found) >= 5, doc
        assert any("mocapdmp train" in code for _, _, code in found), doc


def test_the_guide_shows_bvh_data_with_its_attribution():
    guide = (ROOT / "docs" / "guide.md").read_text()
    code = "".join(c for _, _, c in blocks(ROOT / "docs" / "guide.md"))
    assert "## Your own BVH data" in guide
    for command in ("mocapdmp import-bvh bandai1/", "--out bandai-walk-to-run.bvh", "--missing right-leg"):
        assert command in code
    attribution = "Bandai-Namco-Research-Motiondataset, Bandai Namco Research Inc., CC BY-NC 4.0"
    for doc in ("README.md", "docs/guide.md", "docs/bvh.md", "docs/benchmarks.md"):
        assert attribution in " ".join((ROOT / doc).read_text().split()), doc
    assert "mocapdmp import-bvh" in "".join(c for _, _, c in blocks(ROOT / "README.md"))


@pytest.fixture()
def mirror(cmu35):
    """A local HTTP server with the CMU database's layout: /subjects/35/35.asf and 35_01.amc (the published files)."""
    root = cmu35

    class Handler(http.server.SimpleHTTPRequestHandler):
        def translate_path(self, path: str) -> str:
            name = path.rsplit("/", 1)[-1]
            if path.startswith("/subjects/35/") and name in ("35.asf", "35_01.amc"):
                return str(root / name)
            return str(root / "no-such-file")

        def log_message(self, *args: object) -> None:
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Handler, directory=str(root)))
    thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.02}, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()


def test_the_warm_mocapdmp_runs_commands_as_a_process_would(warm_mocapdmp, tmp_path):
    """The ``mocapdmp`` the document tests run: arguments, working folder, output and exit status pass through."""
    env = warm_mocapdmp.environment({**os.environ, "PATH": os.pathsep.join([str(Path(sys.executable).parent),
                                                                            os.environ["PATH"]])})
    ok = subprocess.run(["bash", "-c", "mocapdmp --version > v.txt"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    assert (tmp_path / "v.txt").read_text().startswith("mocapdmp ")
    bad = subprocess.run(["bash", "-c", "mocapdmp info no-such.h5"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert bad.returncode == 1 and "no-such.h5" in bad.stderr and "Traceback" not in bad.stderr
    usage = subprocess.run(["bash", "-c", "mocapdmp train"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert usage.returncode == 2, usage.stderr
    # standard input: the guide's `head ... | mocapdmp stream ... > FILE` must fill FILE (test_every_command_runs)


@pytest.mark.parametrize("doc", DOCUMENTS)
def test_every_command_runs(doc, cmu35, bandai1, mirror, warm_mocapdmp, tmp_path):
    (tmp_path / "cmu35").symlink_to(cmu35)
    (tmp_path / "bandai1").symlink_to(bandai1)
    env = {**os.environ, "MOCAPDMP_CMU_URL": mirror, "COLUMNS": "120", "MOCAPDMP_MAX_STEPS": "30"}
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env = warm_mocapdmp.environment(env)
    for line, language, code in blocks(ROOT / doc):
        cmd = ["bash", "-euo", "pipefail", "-c", code] if language == "bash" else [sys.executable, "-c", code]
        proc = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True)
        assert proc.returncode == 0, f"{doc}, block at line {line} failed:\n{code}\n{proc.stderr[-3000:]}"
        for name in redirected(code) if language == "bash" else []:  # what a command printed reached its file
            assert (tmp_path / name).stat().st_size > 0, f"{doc}, block at line {line}: {name} is empty"


def redirected(code: str) -> list[str]:
    """The files a bash block sends standard output to (``> FILE``), outside comments."""
    out = []
    for ln in code.splitlines():
        ln = ln.split(" #", 1)[0]
        out += re.findall(r"(?<![0-9&>])>\s*([\w.\-/]+)", ln)
    return out
