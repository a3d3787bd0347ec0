"""Writing a result motion where the user asked: an AMC file or a dataset file."""

from __future__ import annotations

from os import PathLike
from pathlib import Path

from ..core.errors import ConfigError
from ..core.motion import Motion
from ..io import add_motions, write_amc

MOTION_SUFFIXES = {".amc": "AMC", ".h5": "HDF5", ".hdf5": "HDF5"}


def check_motion_output(out: str | PathLike[str]) -> Path:
    path = Path(out)
    if path.suffix.lower() not in MOTION_SUFFIXES:
        raise ConfigError(f"--out {path}: expected a file ending in {', '.join(MOTION_SUFFIXES)}")
    return path


def write_motion_output(motion: Motion, out: str | PathLike[str], *, force: bool = False) -> Path:
    """Write ``motion`` as AMC (a complete motion) or add it to a dataset file.

    An existing AMC file is replaced only with ``force``; in an existing
    dataset file a motion of the same name is replaced only with ``force``.
    """
    path = check_motion_output(out)
    if path.suffix.lower() == ".amc":
        return write_amc(motion, path, force=force)
    return add_motions(path, [motion], force=force)
