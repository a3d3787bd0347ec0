"""The layers contract (pyproject's [tool.importlinter]) holds for the whole package."""

from __future__ import annotations

import subprocess
import sys

from .helpers import ROOT


def test_import_contracts_hold():
    proc = subprocess.run(
        [sys.executable, "-c", "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "BROKEN" not in proc.stdout and "KEPT" in proc.stdout


def test_reading_a_file_does_not_import_torch():
    code = "import sys, mocapdmp.io, mocapdmp.core; assert 'torch' not in sys.modules and 'typer' not in sys.modules"
    assert subprocess.run([sys.executable, "-c", code], cwd=ROOT).returncode == 0
