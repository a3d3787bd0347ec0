"""Folders of CMU files: their skeleton, and which trial is which movement."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path

from ..core.errors import ConfigError
from ..core.motion import Motion

DEFAULT_LABELS_35 = {"walk": "01-16,28,30-34", "run": "17,19-26"}
"""Subject 35's trials by movement."""


def parse_ranges(text: str, *, highest: int = 9999) -> list[int]:
    """``01-16,28,30-34`` to ``[1, ..., 16, 28, 30, ..., 34]``; numbers above ``highest`` are refused."""
    out: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        m = re.fullmatch(r"(\d{1,9})(?:-(\d{1,9}))?", part, re.ASCII)
        if not m:
            shown = part if len(part) <= 40 else part[:40] + "..."
            raise ConfigError(f"expected trial numbers like 01-16,28, got {shown!r}")
        lo, hi = int(m.group(1)), int(m.group(2) or m.group(1))
        if hi < lo:
            raise ConfigError(f"empty range {part!r}")
        if hi > highest:
            raise ConfigError(f"trial numbers go up to {highest}, got {hi} in {part!r}")
        out.extend(range(lo, hi + 1))
    return out


def parse_labels(items: Sequence[str]) -> dict[str, list[int]]:
    """``["walk=01-16,28", "run=17,19-26"]`` to ``{"walk": [...], "run": [...]}``."""
    out: dict[str, list[int]] = {}
    for item in items:
        label, sep, ranges = item.partition("=")
        if not sep or not label.strip():
            raise ConfigError(f"--labels {item!r}: expected LABEL=TRIALS, e.g. walk=01-16,28")
        out[label.strip()] = parse_ranges(ranges)
    return out


def trial_number(path: Path) -> int | None:
    """The trial of ``35_07.amc`` (7), or None."""
    m = re.search(r"_(\d+)$", path.stem)
    return int(m.group(1)) if m else None


@dataclass(frozen=True)
class CmuFolder:
    """A folder's AMC files grouped by movement, and their skeleton."""

    asf: Path
    files: dict[str, list[Path]]
    notes: tuple[str, ...] = field(default=())

    def read(self, fps: float) -> tuple[Motion, ...]:
        """Every file as a labelled motion (AMC files do not record their frame rate: give it)."""
        from ..io import read_amc, read_asf

        skeleton = read_asf(self.asf)
        return tuple(read_amc(p, skeleton, fps=fps, label=label) for label, paths in self.files.items() for p in paths)


def cmu_folder(folder: str | PathLike[str], *, asf: str | PathLike[str] | None = None, labels: Sequence[str] = ()) -> CmuFolder:
    """The AMC files of ``folder`` by label.

    The skeleton defaults to the one ``.asf`` in the folder or its parent.
    ``labels`` map trial numbers to movements (``walk=01-16,28``); without
    them subject 35's files get its walk and run trials, others one label,
    ``movement``. Files in no range are left out (and noted).
    """
    root = Path(folder)
    files = sorted(root.glob("*.amc"))
    if not files:
        raise ConfigError(f"{root}: no .amc files there")
    if asf is None:
        found = sorted(root.glob("*.asf")) or sorted(root.parent.glob("*.asf"))
        if len(found) != 1:
            raise ConfigError(f"{root}: found {len(found)} .asf files in it and its parent; choose one with --asf")
        asf = found[0]
    mapping = parse_labels(labels) if labels else None
    if mapping is None and all(p.stem.startswith("35_") for p in files):
        mapping = {k: parse_ranges(v) for k, v in DEFAULT_LABELS_35.items()}
    groups: dict[str, list[Path]] = {}
    notes: list[str] = []
    for p in files:
        label = "movement"
        if mapping is not None:
            trial = trial_number(p)
            label = next((lab for lab, trials in mapping.items() if trial in trials), "")
            if not label:
                notes.append(f"{p.name} is in no --labels range; left out")
                continue
        groups.setdefault(label, []).append(p)
    return CmuFolder(asf=Path(asf), files=groups, notes=tuple(notes))
