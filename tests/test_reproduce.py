"""benchmarks/reproduce.py --quick runs every experiment end to end and writes its report."""

from __future__ import annotations

import re
import subprocess
import sys

from .helpers import ROOT


def test_reproduce_quick(cmu35, tmp_path):
    proc = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "reproduce.py"), "--quick", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    text = (tmp_path / "reproduction.md").read_text()
    sections = re.findall(r"^## (\d+)\. ", text, flags=re.M)
    assert sections == [str(i) for i in range(1, 11)]
    verdicts = re.findall(r"\*\*Verdict: (confirmed|contradicted|changed)\.\*\*", text)
    assert len(verdicts) == 10
    assert "Quick mode" in text and "seed 0" in text
    for name in ("exp5-loss.png", "exp6-reconstruction.png", "exp8-joints.png", "exp9-latent.png", "exp9-walk-to-run.png"):
        assert (tmp_path / "reproduction" / name).stat().st_size > 1000
        assert f"reproduction/{name}" in text
