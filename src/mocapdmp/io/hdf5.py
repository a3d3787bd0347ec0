"""HDF5 files of mocapdmp: the only code that knows their keys and schema versions.

Every file has root attributes ``format`` (``mocapdmp.dataset``,
``mocapdmp.checkpoint``), an integer ``schema_version`` and ``created_by``
(``mocapdmp X.Y.Z``). A file written by a newer schema is refused; an older
one is upgraded on reading by explicit steps (:data:`UPGRADES`).

Layout shared by every file that holds motions::

    /skeleton            attrs: name, angle_unit, length_unit, mass_unit
    /skeleton/asf        the original ASF text (bytes, written back unchanged)
    /skeleton/bones      table: id, name, parent, dof, length, direction, axis, axis_order
    /motions/<name>      attrs: fps, label, source, source_sha256, angle_unit
    /motions/<name>/values    float64 (n_frames, n_channels), gzip, chunked along time
    /motions/<name>/channels  str (n_channels,)
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Sequence
from os import PathLike
from pathlib import Path

import h5py
import numpy as np

from .. import __version__
from ..core.dataset import Dataset, check_motion_name
from ..core.errors import DataError, FileFormatError, MocapDmpError, OutputExistsError, SchemaVersionError, SkeletonMismatchError
from ..core.motion import Motion
from ..core.skeleton import Skeleton
from ._text import decode_text, encode_text
from .asf import parse_asf
from .atomic import atomic_path

DATASET_FORMAT = "mocapdmp.dataset"
DATASET_SCHEMA = 1
CREATED_BY = f"mocapdmp {__version__}"

_STR = h5py.string_dtype("utf-8")

UPGRADES: dict[tuple[str, int], Callable[[h5py.File], None]] = {}
"""Steps that bring an in-memory view of an old file to the next schema version: ``(format, from_version) -> step``."""


def _open_error(path: Path, exc: OSError) -> MocapDmpError:
    if not path.exists():
        return MocapDmpError("no such file", path=path)
    return FileFormatError("not an HDF5 file (expected a mocapdmp .h5 file)", path=path)


@contextlib.contextmanager
def open_file(path: str | PathLike[str], formats: Sequence[str], supported: dict[str, int]) -> Iterator[h5py.File]:
    """Open a mocapdmp HDF5 file for reading and check its header.

    Parameters
    ----------
    formats
        The ``format`` values accepted.
    supported
        The newest schema version this code reads, per format.
    """
    p = Path(path)
    try:
        f = h5py.File(p, "r")
    except OSError as exc:
        raise _open_error(p, exc) from None
    with f:
        check_header(f, p, formats, supported)
        yield f


def check_header(f: h5py.File, path: Path, formats: Sequence[str], supported: dict[str, int]) -> tuple[str, int]:
    """The file's format and schema version; errors for a foreign or newer file."""
    fmt = f.attrs.get("format")
    if isinstance(fmt, bytes):
        fmt = fmt.decode()
    if fmt is None:
        raise FileFormatError("not a mocapdmp file (no 'format' attribute)", path=path)
    if fmt not in formats:
        raise FileFormatError(f"is a {fmt} file, expected {' or '.join(formats)}", path=path)
    try:
        version = int(f.attrs["schema_version"])
    except (KeyError, TypeError, ValueError):
        raise FileFormatError("has no integer 'schema_version' attribute", path=path) from None
    newest = supported[fmt]
    if version > newest:
        made_by = f.attrs.get("created_by", "a newer mocapdmp")
        raise SchemaVersionError(
            f"{fmt} schema version {version} (written by {made_by}) is newer than this "
            f"mocapdmp {__version__} reads (up to {newest}); upgrade mocapdmp",
            path=path,
        )
    if version < 1:
        raise FileFormatError(f"invalid schema_version {version}", path=path)
    return fmt, version


def write_header(f: h5py.File, fmt: str, version: int) -> None:
    f.attrs["format"] = fmt
    f.attrs["schema_version"] = np.int64(version)
    f.attrs["created_by"] = CREATED_BY


def _strings(values: Sequence[str]) -> np.ndarray:
    return np.array(list(values), dtype=object)


def _read_strings(ds: h5py.Dataset) -> tuple[str, ...]:
    return tuple(s.decode() if isinstance(s, bytes) else str(s) for s in ds[()])


def write_skeleton(f: h5py.File, skeleton: Skeleton) -> None:
    """Store the skeleton: its original ASF bytes and a parsed table for other tools."""
    g = f.require_group("skeleton")
    g.attrs["name"] = skeleton.name
    g.attrs["angle_unit"] = skeleton.units.angle
    g.attrs["length_unit"] = skeleton.units.length
    g.attrs["mass_unit"] = skeleton.units.mass
    raw = encode_text(skeleton.asf_text)
    try:
        raw.decode("utf-8")  # stored as text where it is text, so h5dump shows it
        g.create_dataset("asf", data=skeleton.asf_text, dtype=_STR)
    except UnicodeDecodeError:
        g.create_dataset("asf", data=np.void(raw))
    parents = skeleton.parents
    table = np.array(
        [
            (
                b.id,
                b.name.encode(),
                parents.get(b.name, "").encode(),
                " ".join(b.dof).encode(),
                b.length,
                b.direction,
                b.axis,
                b.axis_order.encode(),
            )
            for b in skeleton.bones
        ],
        dtype=[
            ("id", "i4"),
            ("name", "S32"),
            ("parent", "S32"),
            ("dof", "S32"),
            ("length", "f8"),
            ("direction", "f8", (3,)),
            ("axis", "f8", (3,)),
            ("axis_order", "S3"),
        ],
    )
    g.create_dataset("bones", data=table)


def read_skeleton(f: h5py.File, path: Path) -> Skeleton:
    try:
        raw = f["skeleton/asf"][()]
    except KeyError:
        raise FileFormatError("has no /skeleton/asf", path=path) from None
    data = raw.tobytes() if isinstance(raw, np.void) else (raw if isinstance(raw, bytes) else encode_text(str(raw)))
    return parse_asf(decode_text(data, path=f"{path}:/skeleton/asf", kind="ASF"), path=f"{path}:/skeleton/asf")


def write_motion(f: h5py.File, motion: Motion, group: str = "motions") -> None:
    """Store one motion under ``/<group>/<name>``."""
    check_motion_name(motion.name)
    parent = f[group] if group in f else f.create_group(group, track_order=True)
    g = parent.create_group(motion.name)
    n_frames, n_channels = motion.values.shape
    g.create_dataset(
        "values",
        data=motion.values,
        compression="gzip",
        compression_opts=4,
        chunks=(max(1, min(n_frames, 512)), max(1, n_channels)) if n_frames and n_channels else None,
        shuffle=True,
    )
    g.create_dataset("channels", data=_strings(motion.channels), dtype=_STR)
    g.attrs["fps"] = float(motion.fps)
    g.attrs["label"] = motion.label or ""
    g.attrs["source"] = motion.source or ""
    g.attrs["source_sha256"] = motion.source_sha256 or ""
    g.attrs["angle_unit"] = motion.skeleton.units.angle


def read_motion(g: h5py.Group, skeleton: Skeleton, path: Path) -> Motion:
    try:
        values = g["values"][()]
        channels = _read_strings(g["channels"])
        fps = float(g.attrs["fps"])
    except KeyError as exc:
        raise FileFormatError(f"motion {g.name} lacks {exc.args[0] if exc.args else 'a field'}", path=path) from None
    unit = g.attrs.get("angle_unit", skeleton.units.angle)
    if unit != skeleton.units.angle:
        raise FileFormatError(f"motion {g.name} is in {unit}, its skeleton in {skeleton.units.angle}", path=path)
    return Motion(
        values=values,
        channels=channels,
        fps=fps,
        skeleton=skeleton,
        name=g.name.rsplit("/", 1)[-1],
        label=str(g.attrs.get("label", "")) or None,
        source=str(g.attrs.get("source", "")) or None,
        source_sha256=str(g.attrs.get("source_sha256", "")) or None,
    )


def read_motions(f: h5py.File, path: Path, group: str = "motions") -> Dataset:
    skeleton = read_skeleton(f, path)
    motions = []
    if group in f:
        for name in f[group]:
            motions.append(read_motion(f[group][name], skeleton, path))
    return Dataset(skeleton=skeleton, motions=tuple(motions))


# --- dataset files ---------------------------------------------------------

MOTION_FILE_FORMATS: dict[str, int] = {DATASET_FORMAT: DATASET_SCHEMA}
"""Formats whose files hold ``/skeleton`` and ``/motions`` (checkpoints register here too)."""


def read_dataset(path: str | PathLike[str]) -> Dataset:
    """Read the skeleton and every motion of a mocapdmp HDF5 file.

    Works on any mocapdmp file that holds motions (datasets, generated results,
    checkpoints).
    """
    p = Path(path)
    with open_file(p, list(MOTION_FILE_FORMATS), MOTION_FILE_FORMATS) as f:
        return read_motions(f, p)


def read_file_info(path: str | PathLike[str]) -> dict[str, object]:
    """Header attributes of a mocapdmp HDF5 file: format, schema_version, created_by."""
    p = Path(path)
    with open_file(p, list(MOTION_FILE_FORMATS), MOTION_FILE_FORMATS) as f:
        return {
            "format": str(f.attrs["format"]),
            "schema_version": int(f.attrs["schema_version"]),
            "created_by": str(f.attrs.get("created_by", "")),
        }


def write_dataset(path: str | PathLike[str], dataset: Dataset, *, force: bool = False) -> Path:
    """Write a new dataset file atomically; refuse to replace one without ``force``."""
    p = Path(path)
    with atomic_path(p, force=force) as tmp:
        with h5py.File(tmp, "w") as f:
            write_header(f, DATASET_FORMAT, DATASET_SCHEMA)
            write_skeleton(f, dataset.skeleton)
            f.create_group("motions", track_order=True)
            for m in dataset.motions:
                write_motion(f, m)
    return p


def add_motions(path: str | PathLike[str], motions: Sequence[Motion], *, force: bool = False) -> Path:
    """Add motions to a dataset file, creating it if needed.

    The file is changed atomically (a copy is edited, then renamed over it).
    A motion whose name is already in the file is an error, unless ``force``
    replaces it. The motions must be on the file's skeleton.
    """
    if not motions:
        raise DataError("no motions to add")
    p = Path(path)
    skeleton = motions[0].skeleton
    Dataset(skeleton=skeleton, motions=tuple(motions))  # names unique, one skeleton
    if not p.exists():
        return write_dataset(p, Dataset(skeleton=skeleton, motions=tuple(motions)))
    with open_file(p, [DATASET_FORMAT], {DATASET_FORMAT: DATASET_SCHEMA}) as f:
        stored = read_skeleton(f, p)
        existing = set(f["motions"]) if "motions" in f else set()
    if not stored.same_structure(skeleton):
        raise SkeletonMismatchError("holds motions on another skeleton (bones or dof differ)", path=p)
    clash = sorted(existing & {m.name for m in motions})
    if clash and not force:
        raise OutputExistsError(
            f"already holds motion {clash[0]!r}; pass --force to replace it or --name to choose another", path=p
        )
    with atomic_path(p, copy_existing=True) as tmp:
        with h5py.File(tmp, "a") as f:
            for m in motions:
                if m.name in f["motions"]:
                    del f["motions"][m.name]
                write_motion(f, m.replace(skeleton=stored))
            f.attrs["created_by"] = CREATED_BY
    return p
