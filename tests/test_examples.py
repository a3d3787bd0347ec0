"""Every example runs (small settings, on the shared CMU data).

Each runs as ``python SCRIPT ARGS`` would, in a fork of the warm process
the document tests use (tests/forkserver.py: the examples' time on 2 cores
was mostly importing torch and the rest again); where there is no fork, in
a process of its own.
"""

from __future__ import annotations

import os
import subprocess

import pytest

from .helpers import ROOT


@pytest.mark.parametrize(
    ("script", "extra"),
    [
        ("train_walk_run.py", ["--steps", "20"]),
        ("reconstruct_leg.py", ["--steps", "20", "--test", "35_30"]),
        ("interpolate_render.py", ["--steps", "20", "--frames", "20"]),
    ],
)
def test_example_runs(cmu35, tmp_path, warm_mocapdmp, script, extra):
    out = tmp_path / ("x.amc" if script == "reconstruct_leg.py" else "out")
    proc = subprocess.run(
        [*warm_mocapdmp.python(), str(ROOT / "examples" / script), "--cmu", str(cmu35 / "30fps"), "--asf", str(cmu35 / "35.asf"),
         "--fps", "30", "--out", str(out), *extra],  # fmt: skip
        capture_output=True, text=True, cwd=tmp_path, env=warm_mocapdmp.environment(os.environ),
    )
    assert proc.returncode == 0, proc.stderr
    assert "wrote" in proc.stdout
    assert out.exists()
