"""Work functions for the sweep engines' tests (tests/services/test_sweep*.py): cheap, and quick to import.

Worker processes import this module to find them, so it imports nothing
but the standard library.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path


def arithmetic(shared, cell):  # type: ignore[no-untyped-def]
    """A cell's metrics from its coordinates alone: ``shared`` scales them."""
    if cell.params.get("x") == "boom":
        raise ValueError("this setting cannot be trained")
    return {"m": shared * cell.params["x"] + cell.fold + 0.25 * cell.seed, "pid": os.getpid()}


def killed_once(shared, cell):  # type: ignore[no-untyped-def]
    """Fold 1 waits to be killed the first time (its pid written for the test); fold 3's worker, if ``shared[1]``,
    dies every time (SIGKILL, as the kernel's OOM killer or `kill -9` would); every other call works."""
    folder, fold3_dies = Path(shared[0]), shared[1]
    if cell.fold == 1:
        marker = folder / "fold1.pid"
        first = not marker.exists()
        marker.write_text(f"{os.getpid()}\n")
        if first:
            time.sleep(120)  # the test kills this process with SIGKILL long before
    elif cell.fold == 3 and fold3_dies:
        os.kill(os.getpid(), signal.SIGKILL)
    else:
        time.sleep(0.05)
    return {"m": float(cell.fold)}


def slow(shared, cell):  # type: ignore[no-untyped-def]
    time.sleep(shared)
    return {"m": float(cell.fold)}


def held_from_fold_2(shared, cell):  # type: ignore[no-untyped-def]
    """Folds 0 and 1 take ``shared`` seconds; from fold 2 on a cell waits (up to 10 minutes) for the test's Ctrl-C,
    so the interrupt always lands in a cell, however slowly a busy machine lets the test see the first two."""
    time.sleep(shared if cell.fold < 2 else 600.0)
    return {"m": float(cell.fold)}


TRIALS = ((2, "walk"), (3, "walk"), (4, "walk"), (17, "run"), (19, "run"), (20, "run"))
"""Six CMU subject-35 trials at 30 fps: three walks, three runs (the sweep tests' dataset)."""


def six_trials(cmu35: Path, out: Path, frames: int = 24) -> Path:
    """A dataset file of the first ``frames`` frames of :data:`TRIALS` (imports mocapdmp only when called)."""
    from mocapdmp.core.dataset import Dataset
    from mocapdmp.io import read_amc, read_asf, write_dataset

    skeleton = read_asf(cmu35 / "35.asf")
    motions = [read_amc(cmu35 / "30fps" / f"35_{n:02d}.amc", skeleton, fps=30, label=label).frames(0, frames)
               for n, label in TRIALS]  # fmt: skip
    return write_dataset(out, Dataset(skeleton=skeleton, motions=tuple(motions)))


def diverges(shared, cell):  # type: ignore[no-untyped-def]
    """Fold 0's training diverged: its rollout is NaN, its other metric is not."""
    return {"rollout": float("nan") if cell.fold == 0 else 1.0, "observe:10": 2.0}
