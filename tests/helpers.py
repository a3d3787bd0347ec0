"""Helpers the tests share (paths, trial lists, small builders)."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"

WALK_TRIALS = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 28, 30, 31, 32, 33, 34]
RUN_TRIALS = [17, 19, 20, 21, 22, 23, 24, 25, 26]

COLLECTED = pytest.StashKey[set]()
"""``config.stash[COLLECTED]``: the node ids this run collected, before ``-k``, ``-m`` or ``--deselect`` (conftest.py)."""


def all_cmu_amc(cmu35: Path) -> list[tuple[Path, float]]:
    """Every AMC file of the shared data with its frame rate."""
    files = [(cmu35 / "35_01.amc", 120.0)]
    files += [(p, 30.0) for p in sorted((cmu35 / "30fps").glob("*.amc"))]
    return files
