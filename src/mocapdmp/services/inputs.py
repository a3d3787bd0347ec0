"""Inputs as users give them: dataset files, ``FILE.h5:MOTION``, AMC files with their ASF and fps, or BVH files."""

from __future__ import annotations

from collections.abc import Sequence
from os import PathLike
from pathlib import Path

import numpy as np

from ..core.dataset import check_label
from ..core.errors import ConfigError, DataError, MocapDmpError, UnknownNameError
from ..core.motion import Motion
from ..core.skeleton import Skeleton
from ..io import read_amc, read_asf, read_dataset
from .dataset import no_motions_message, pick_motion, read_bvh_motion
from .notes import input_notes, rate_notes, unlabelled_note  # noqa: F401 - the notes' home; re-exported

AMC_SUFFIXES = (".amc",)
BVH_SUFFIXES = (".bvh",)


def split_motion_ref(text: str) -> tuple[Path, str | None]:
    """``DATA.h5:MOTION`` to ``(DATA.h5, MOTION)``; a plain path to ``(path, None)``."""
    path = Path(text)
    if path.exists() or ":" not in text:
        return path, None
    file, _, name = text.rpartition(":")
    if not file:
        return path, None
    return Path(file), (name or None)


def is_amc(path: str | PathLike[str]) -> bool:
    return Path(path).suffix.lower() in AMC_SUFFIXES


def is_bvh(path: str | PathLike[str]) -> bool:
    return Path(path).suffix.lower() in BVH_SUFFIXES


def load_motions(
    inputs: Sequence[str | PathLike[str]],
    *,
    asf: str | PathLike[str] | None = None,
    fps: float | None = None,
    label: str | None = None,
    motions: Sequence[str] = (),
    select_label: str | None = None,
    notes: list[str] | None = None,
) -> tuple[Motion, ...]:
    """Read motions from dataset files, ``FILE.h5:MOTION`` references, AMC and BVH files.

    Parameters
    ----------
    inputs
        Paths. AMC files need ``asf`` and ``fps`` (and take ``label``). BVH
        files carry their skeleton and frame rate (``fps`` overrides it) and
        take ``label``; they are read as ``import-bvh`` reads them
        (:func:`mocapdmp.services.dataset.read_bvh_motion`).
    motions
        Keep only motions with these names.
    select_label
        Keep only motions with this label.
    notes
        If given, :func:`rate_notes` of the motions read from AMC and BVH
        files are appended to it (dataset files were checked when imported).
    """
    if not inputs:
        raise ConfigError("no input given")
    check_label(label)
    check_label(select_label)
    skeleton: Skeleton | None = None
    out: list[Motion] = []
    for item in inputs:
        text = str(item)
        if is_amc(text):
            if asf is None or fps is None:
                raise ConfigError(f"{text}: an AMC input needs --asf SKELETON.asf and --fps N (AMC files do not record their frame rate)")
            if skeleton is None:
                skeleton = read_asf(asf)
            out.append(read_amc(text, skeleton, fps=fps, label=label))
            if notes is not None:
                notes.extend(rate_notes(out[-1]))
            continue
        if is_bvh(text):
            out.append(read_bvh_motion(text, fps=fps, label=label))
            if notes is not None:
                notes.extend(rate_notes(out[-1]))
            continue
        path, name = split_motion_ref(text)
        dataset = read_dataset(path)
        if name is not None:
            out.append(pick_motion(dataset, name, path))
        elif not dataset.motions:
            raise DataError(no_motions_message(path), path=path)
        else:
            out.extend(dataset.motions)
    if motions:
        by_name = {m.name: m for m in out}
        missing = [n for n in motions if n not in by_name]
        if missing:
            raise UnknownNameError("motion", missing[0], by_name)
        out = [by_name[n] for n in motions]
    if select_label is not None:
        chosen = [m for m in out if m.label == select_label]
        if not chosen:
            labels = sorted({m.label for m in out if m.label})
            raise UnknownNameError("label", select_label, labels)
        out = chosen
    if not out:
        raise MocapDmpError("the inputs hold no motions")
    return tuple(out)


def load_motion(
    item: str | PathLike[str],
    *,
    asf: str | PathLike[str] | None = None,
    fps: float | None = None,
    label: str | None = None,
    motion: str | None = None,
    notes: list[str] | None = None,
) -> Motion:
    """Exactly one motion: an AMC or BVH file, ``FILE.h5:MOTION``, or a file with one motion (or ``motion``).

    ``notes`` as :func:`load_motions` has it.
    """
    found = load_motions([item], asf=asf, fps=fps, label=label, motions=[motion] if motion else (), notes=notes)
    if len(found) != 1:
        raise ConfigError(
            f"{item} holds {len(found)} motions; name one as FILE.h5:MOTION ({', '.join(m.name for m in found)})"
        )
    return found[0]


# --- what a frame rate makes of a motion -----------------------------------------------
def check_amc_files(files: Sequence[str | PathLike[str]]) -> None:
    """Refuse a BVH file given as AMC (by its suffix or its first line), pointing at ``import-bvh``."""
    for f in files:
        path = Path(f)
        first = ""
        if path.is_file():  # a FIFO or a device is never opened here: the reader refuses it in one line
            try:
                with open(path, "rb") as fh:
                    first = fh.read(64).decode("latin-1").lstrip().upper()
            except OSError:
                pass  # the reader says what is wrong with it
        if is_bvh(path) or first.startswith("HIERARCHY"):
            raise ConfigError(f"{path} is a BVH file, not AMC: import it with mocapdmp import-bvh {path} --out FILE.h5")
