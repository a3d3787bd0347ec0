"""HDF5 files of mocapdmp: the only code that knows their keys and schema versions.

Every file has root attributes ``format`` (``mocapdmp.dataset``,
``mocapdmp.checkpoint``), an integer ``schema_version`` and ``created_by``
(``mocapdmp X.Y.Z``). A file written by a newer schema is refused; an older
one is read by the rules of its version and upgraded by explicit steps
(:data:`UPGRADES`) before anything is added to it.

Layout shared by every file that holds motions (schema 2)::

    /skeleton            attrs: kind (asf or bvh), name, angle_unit, length_unit, mass_unit
    ASF skeletons:
    /skeleton/asf        the original ASF text (bytes, written back unchanged); attr sha256
    /skeleton/bones      table: id, name, parent, dof, length, direction, axis, axis_order
    BVH skeletons (attrs also length_name, metres_per_unit, up_axis):
    /skeleton/bvh        the BVH header text as read (HIERARCHY up to MOTION); attr sha256
    /skeleton/joints     table: name, parent, offset, channels, end_site (for other tools)
    /motions/<name>      attrs: fps, label, source, source_sha256, angle_unit
    /motions/<name>/values    float64 (n_frames, n_channels), Fletcher-32, chunked along time; attr sha256
    /motions/<name>/channels  str (n_channels,); attr sha256
    /motions/<name>/skeleton  BVH only, where the motion's own header differs from
                              /skeleton/bvh (same joints and channels, other OFFSETs);
                              attrs name, sha256

Schema 1 (mocapdmp before BVH) has no ``kind``: its skeletons are ASF. The
skeleton read from ``/skeleton`` is the file's; a motion with a header of
its own is read on that header's skeleton, so every motion is written back
with exactly the hierarchy it came with (Bandai-Namco's files come with three
header variants whose End Site and lower-leg OFFSETs differ).

Integrity: every numeric array is written with HDF5's Fletcher-32 checksum
filter, and every text dataset (which HDF5 cannot filter) carries the
SHA-256 of its text in an attribute ``sha256``; numeric arrays
(stored uncompressed) carry the SHA-256 of their bytes too: Fletcher-32 sums
16-bit words modulo 65535, so it cannot tell 0x0000 from 0xFFFF, and zero
bytes of an uncompressed array turned to 0xFF would go unseen. A mismatch is reported as a
damaged file. Files written before these were added have neither and still
read.

Every attribute is covered too: each object with attributes carries
``attrs_sha256``, the SHA-256 of its other attributes (names, types and
values: :func:`attrs_digest`), so one flipped bit in a motion's ``fps`` or
``label`` is a damaged file, not a motion at 1.97e6 fps. In a file whose
root carries it, an object with attributes but no digest is damaged too.

Reading trusts nothing: every array is checked against the schema (that it
is there, its type, its number of dimensions and its shape relative to the
others) and against the file (its data is stored in the file, not only
declared; it is not a link to other files, through however many soft
links; it declares no more than :mod:`mocapdmp.core.limits` allows, and a
compressed one no more than ``MAX_EXPANSION`` times its stored bytes, all
the arrays of a file no more than that times the file's size) before
anything is allocated, so a crafted or damaged file gives one line naming
the file and the array. Only regular files are opened (a FIFO would block).

Writing builds the file in memory (h5py's ``core`` driver) and writes its
image in one piece: HDF5 itself never writes to the disk, so a full disk
is one error (:func:`mocapdmp.io.atomic.write_file`) instead of HDF5's
crash (a segmentation fault when its file handles are released).
"""

from __future__ import annotations

import contextlib
import contextvars
import hashlib
import json
import math
import os
import stat
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from .. import __version__
from ..core.dataset import Dataset, check_label, check_motion_name
from ..core.errors import ConfigError, DataError, FileFormatError, MocapDmpError, OutputExistsError, SchemaVersionError, SkeletonMismatchError
from ..core.limits import MAX_ARRAY_BYTES, MAX_EXPANSION, MAX_TEXT_BYTES, motion_problem
from ..core.motion import Motion
from ..core.skeleton import Skeleton
from ._text import decode_text, encode_text, file_kind, quote
from .asf import parse_asf
from .atomic import atomic_path, write_file, writer_lock

DATASET_FORMAT = "mocapdmp.dataset"
DATASET_SCHEMA = 2
CREATED_BY = f"mocapdmp {__version__}"

_STR = h5py.string_dtype("utf-8")
_MAX_TEXT_BYTES = MAX_TEXT_BYTES  # an ASF or a config: far below this
ATTRS_DIGEST = "attrs_sha256"
"""The attribute that holds the SHA-256 of an object's other attributes."""
MAX_LINK_DEPTH = 16
"""Soft links followed in a row at most (HDF5's own limit)."""
_BUDGET_SLACK = 4 << 20  # a tiny file may still declare this much (its arrays compressed)

SKELETON_KINDS = ("asf", "bvh")


def _upgrade_1_to_2(f: h5py.File) -> None:
    """Schema 1 -> 2: the skeleton gets its ``kind``; every schema-1 skeleton is an ASF one."""
    g = f["skeleton"]
    if "kind" not in g.attrs:
        g.attrs["kind"] = "asf"


UPGRADES: dict[tuple[str, int], Callable[[h5py.File], None]] = {(DATASET_FORMAT, 1): _upgrade_1_to_2}
"""Steps that bring a writable old file to the next schema version: ``(format, from_version) -> step``.

Reading does not change a file: it reads an old file by the rules of its
version (``schema_version`` 1: no ``kind``, an ASF skeleton), which are the
ones these steps write down. :func:`add_motions` applies them to its copy
of an old file before adding to it.
"""


# --- the file being read ------------------------------------------------------


@dataclass
class _Reading:
    """What :func:`open_file` knows about the file its block reads: its bytes left to allocate, its digests."""

    path: Path
    budget: int
    sealed: bool = False
    verified: dict[str, dict[str, Any]] = field(default_factory=dict)


_reading: contextvars.ContextVar[_Reading | None] = contextvars.ContextVar("mocapdmp_hdf5_reading", default=None)


def _canonical(value: object) -> object:
    """An attribute value as JSON-able data that tells every type and bit apart."""
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "OSUV":
            return ["array", value.dtype.str, list(value.shape), [_canonical(v) for v in value.ravel().tolist()]]
        data = np.ascontiguousarray(value, dtype=value.dtype.newbyteorder("<")).tobytes()
        return ["array", value.dtype.str, list(value.shape), hashlib.sha256(data).hexdigest()]
    if isinstance(value, (bytes, np.bytes_)):
        return ["bytes", bytes(value).hex()]
    if isinstance(value, str):
        return ["str", value]
    if isinstance(value, (bool, np.bool_)):
        return ["bool", bool(value)]
    if isinstance(value, (int, np.integer)):
        return ["int", int(value)]
    if isinstance(value, (float, np.floating)):
        return ["float", float(value).hex()]
    return ["other", type(value).__name__, repr(value)]


def attrs_digest(attrs: Mapping[str, Any]) -> str:
    """SHA-256 of attributes (but :data:`ATTRS_DIGEST`): every name, type and value."""
    items = [[k, _canonical(attrs[k])] for k in sorted(attrs) if k != ATTRS_DIGEST]
    return hashlib.sha256(json.dumps(items, ensure_ascii=True).encode("ascii")).hexdigest()


def seal(obj: h5py.HLObject, attrs: Mapping[str, Any] | None = None) -> None:
    """Write :data:`ATTRS_DIGEST` of ``obj``'s attributes (after its last attribute is written).

    ``attrs`` are all of them as written, if the caller has them (reading
    them back from HDF5 costs a quarter of a millisecond each).
    """
    obj.attrs[ATTRS_DIGEST] = attrs_digest(dict(obj.attrs) if attrs is None else attrs)


def set_attrs(obj: h5py.HLObject, attrs: Mapping[str, Any]) -> None:
    """Give ``obj`` exactly these attributes (it has no others) and their digest."""
    for key, value in attrs.items():
        obj.attrs[key] = value
    seal(obj, attrs)


def seal_new(f: h5py.File, before: set[str] | None = None, *, root: bool = True) -> None:
    """Seal every object of ``f`` with attributes, but those named in ``before`` (there before this write)."""
    todo: list[h5py.HLObject] = []

    def visit(name: str, obj: h5py.HLObject) -> None:
        if before is not None and f"/{name}" in before:
            return
        if len(obj.attrs):
            todo.append(obj)

    f.visititems(visit)
    for obj in todo:
        seal(obj)
    if root:
        seal(f)


def attrs_of(obj: h5py.HLObject, path: Path) -> dict[str, Any]:
    """``obj``'s attributes (but its digest), checked against :data:`ATTRS_DIGEST`.

    Raises
    ------
    FileFormatError
        The digest does not match, or is missing in a file whose root has one.
    """
    state = _reading.get()
    key = obj.name or "/"
    if state is not None and key in state.verified:
        return state.verified[key]
    attrs = dict(obj.attrs)
    stored = attrs.pop(ATTRS_DIGEST, None)
    if stored is not None:
        if isinstance(stored, (bytes, np.bytes_)):
            stored = bytes(stored).decode("ascii", "replace")
        if stored != attrs_digest(attrs):
            raise FileFormatError(
                f"damaged: the attributes of {key} do not match their SHA-256 (the file changed after it was written)",
                path=path,
            )
    elif attrs and state is not None and state.sealed:
        raise FileFormatError(f"damaged: {key} has attributes without their SHA-256 ({ATTRS_DIGEST})", path=path)
    if state is not None:
        state.verified[key] = attrs
    return attrs


def upgrade(f: h5py.File, fmt: str, version: int, newest: int) -> None:
    """Apply :data:`UPGRADES` to a writable file of schema ``version`` up to ``newest``."""
    for v in range(version, newest):
        step = UPGRADES.get((fmt, v))
        if step is None:
            raise FileFormatError(f"no upgrade from {fmt} schema {v} to {v + 1}", path=Path(f.filename))
        step(f)
        f.attrs["schema_version"] = np.int64(v + 1)


def _open_error(path: Path, exc: OSError) -> MocapDmpError:
    if not path.exists():
        return MocapDmpError("no such file", path=path)
    if path.is_dir():
        return MocapDmpError("is a folder, expected a mocapdmp .h5 file", path=path)
    if not os.access(path, os.R_OK):
        return MocapDmpError("cannot read: permission denied", path=path)
    return FileFormatError("not an HDF5 file (expected a mocapdmp .h5 file), or a damaged one", path=path)


@contextlib.contextmanager
def open_file(path: str | PathLike[str], formats: Sequence[str], supported: dict[str, int]) -> Iterator[h5py.File]:
    """Open a mocapdmp HDF5 file for reading and check its header.

    Parameters
    ----------
    formats
        The ``format`` values accepted.
    supported
        The newest schema version this code reads, per format.

    Raises
    ------
    FileFormatError
        Also for damage found while the block reads the file (HDF5 errors,
        checksum mismatches), named with the file.
    """
    p = Path(path)
    try:
        st = os.stat(p)
    except OSError as exc:
        raise _open_error(p, exc) from None
    if stat.S_ISDIR(st.st_mode):
        raise MocapDmpError("is a folder, expected a mocapdmp .h5 file", path=p)
    if not stat.S_ISREG(st.st_mode):  # a FIFO would block for ever, a device is no file of ours
        raise MocapDmpError(f"is {file_kind(st.st_mode)}, expected a mocapdmp .h5 file", path=p)
    try:
        f = h5py.File(p, "r")
    except OSError as exc:
        raise _open_error(p, exc) from None
    state = _Reading(path=p, budget=MAX_EXPANSION * st.st_size + _BUDGET_SLACK)
    token = _reading.set(state)
    try:
        with f:
            state.sealed = ATTRS_DIGEST in f.attrs
            check_header(f, p, formats, supported)
            yield f
    except MocapDmpError:
        raise
    except MemoryError:
        raise DataError("not enough memory to read it", path=p) from None
    except RecursionError:
        raise FileFormatError("damaged file (its structure nests without end)", path=p) from None
    except (OSError, KeyError, ValueError, TypeError, RuntimeError) as exc:
        # h5py's errors for damaged structures (broken links, unreadable headers) land here
        raise FileFormatError(f"damaged file ({type(exc).__name__}: {quote(str(exc), 120)[1:-1]})", path=p) from None
    finally:
        _reading.reset(token)


def check_header(f: h5py.File, path: Path, formats: Sequence[str], supported: dict[str, int]) -> tuple[str, int]:
    """The file's format and schema version; errors for a foreign or newer file."""
    # read before the attributes' digest is checked: a newer file is named as one, whatever it seals
    fmt = _text_attr(f, "format", path, required=False, verify=False)
    if fmt is None:
        raise FileFormatError("not a mocapdmp file (no 'format' attribute)", path=path)
    if fmt not in formats:
        raise FileFormatError(f"is a {quote(fmt)} file, expected {' or '.join(formats)}", path=path)
    raw = f.attrs.get("schema_version")
    if not isinstance(raw, (int, np.integer)) or isinstance(raw, (bool, np.bool_)):
        raise FileFormatError("has no integer 'schema_version' attribute", path=path)
    version = int(raw)
    newest = supported[fmt]
    if version > newest:
        made_by = _text_attr(f, "created_by", path, required=False, verify=False) or "a newer mocapdmp"
        raise SchemaVersionError(
            f"{fmt} schema version {version} (written by {quote(made_by)[1:-1]}) is newer than this "
            f"mocapdmp {__version__} reads (up to {newest}); upgrade mocapdmp",
            path=path,
        )
    if version < 1:
        raise FileFormatError(f"invalid schema_version {version}", path=path)
    attrs_of(f, path)  # now the root's attributes are trusted
    return fmt, version


@contextlib.contextmanager
def new_file(tmp: Path, *, base: Path | None = None, shown: Path | None = None, **options: Any) -> Iterator[h5py.File]:
    """A writable HDF5 file built in memory, written to the new file ``tmp`` in one piece when the block ends.

    ``base`` starts it as a copy of that file (to add to it); ``shown`` is the
    output messages name. HDF5 never writes to the disk itself: on a full disk
    it crashes the process when its handles are released (a segmentation
    fault), where :func:`mocapdmp.io.atomic.write_file` checks the space and
    reports a full disk in one line.
    """
    if base is None:
        f = h5py.File(tmp, "w", driver="core", backing_store=False, **options)
    else:
        f = h5py.File(base, "r+", driver="core", backing_store=False, **options)
    try:
        yield f
        f.flush()
        image = f.id.get_file_image()
    finally:
        f.close()
    write_file(tmp, image, path=shown or tmp)


def write_header(f: h5py.File, fmt: str, version: int, **more: Any) -> None:
    """The root's attributes (``format``, ``schema_version``, ``created_by`` and ``more``), sealed."""
    set_attrs(f, {"format": fmt, "schema_version": np.int64(version), "created_by": CREATED_BY, **more})


# --- checked reading ------------------------------------------------------------


def _text_attr(
    obj: h5py.HLObject, key: str, path: Path, *, required: bool = True, default: str | None = None, verify: bool = True
) -> str | None:
    """A string attribute; bytes are decoded; anything else is an error (checked against the digest unless not ``verify``)."""
    attrs = attrs_of(obj, path) if verify else dict(obj.attrs)
    if key not in attrs:
        if required:
            raise FileFormatError(f"{obj.name} lacks its attribute {key!r}", path=path)
        return default
    value = attrs[key]
    if isinstance(value, (bytes, np.bytes_)):
        value = bytes(value).decode("utf-8", "replace")
    if not isinstance(value, str):
        raise FileFormatError(f"attribute {key!r} of {obj.name} should be text, got {type(value).__name__}", path=path)
    return value


def _number_attr(obj: h5py.HLObject, key: str, path: Path, *, positive: bool = False) -> float:
    """A finite number attribute (positive with ``positive``)."""
    attrs = attrs_of(obj, path)
    if key not in attrs:
        raise FileFormatError(f"{obj.name} lacks its attribute {key!r}", path=path)
    value = attrs[key]
    if isinstance(value, np.ndarray) and value.shape in ((), (1,)):
        value = value.reshape(()).item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise FileFormatError(f"attribute {key!r} of {obj.name} should be a number, got {type(value).__name__}", path=path)
    x = float(value)
    if not math.isfinite(x) or (positive and x <= 0):
        raise FileFormatError(
            f"attribute {key!r} of {obj.name} should be a {'positive' if positive else 'finite'} number, got {x!r}", path=path
        )
    return x


def member(parent: h5py.Group, key: str, path: Path, *, kind: type = h5py.Dataset, required: bool = True) -> h5py.HLObject | None:
    """``parent[key]`` if it is there and of ``kind`` (a dataset or a group); never leaves the file.

    Every link on the way is resolved before anything is opened: soft links
    (to any depth, each checked the same way), and no external link or
    user-defined link anywhere, so no other file, FIFO or device is ever
    opened through a link.
    """
    where = _join(parent.name, key)
    try:
        # ``parent`` was opened by a path of hard links (the root, or an object member() returned): only the
        # link to ``key`` needs resolving, unless it is a soft link, which may lead anywhere
        link = parent.get(key, getlink=True) if "/" not in key else h5py.SoftLink(where)
        if link is None:
            obj = None
        elif isinstance(link, h5py.HardLink):
            obj = parent.get(key)
        else:
            f = parent.file
            target = resolve(f, where, path, where=where)
            obj = f[target] if target is not None else None
    except MocapDmpError:
        raise
    except (KeyError, ValueError, OSError, RuntimeError):
        raise FileFormatError(f"damaged: {where} cannot be opened", path=path) from None
    if obj is None:
        if required:
            raise FileFormatError(f"lacks {where}", path=path)
        return None
    if not isinstance(obj, kind):
        want = "an array" if kind is h5py.Dataset else "a group"
        raise FileFormatError(f"{where} should be {want}", path=path)
    return obj


def _join(group: str | None, key: str) -> str:
    return f"{(group or '').rstrip('/')}/{key}"


def resolve(f: h5py.File, name: str, path: Path, *, where: str, depth: int = 0) -> str | None:
    """The path of hard links only that ``name`` (absolute) leads to in ``f``; ``None`` if nothing is there.

    Raises
    ------
    FileFormatError
        A link on the way leaves the file (an external or user-defined
        link), or soft links lead to one another more than
        :data:`MAX_LINK_DEPTH` times (a cycle).
    """
    if depth > MAX_LINK_DEPTH:
        raise FileFormatError(f"{where} is a soft link in a cycle (or more than {MAX_LINK_DEPTH} in a row)", path=path)
    current = "/"
    for part in (p for p in name.split("/") if p and p != "."):
        group = f[current]  # a path of hard links: opening it follows no link
        if not isinstance(group, h5py.Group):
            return None
        link = group.get(part, getlink=True)
        if link is None:
            return None
        if isinstance(link, h5py.HardLink):
            current = _join(current, part)
        elif isinstance(link, h5py.SoftLink):
            target = link.path if link.path.startswith("/") else _join(current, link.path)
            resolved = resolve(f, target, path, where=where, depth=depth + 1)
            if resolved is None:
                return None  # a dangling soft link: as if nothing were there
            current = resolved
        elif isinstance(link, h5py.ExternalLink):
            via = "" if _join(current, part) == where else f" (through {_join(current, part)})"
            raise FileFormatError(f"{where} is a link to another file{via}", path=path)
        else:
            raise FileFormatError(f"{where} is a link of a kind mocapdmp does not follow", path=path)
    return current


def _memory_bytes() -> int:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 1 << 40


def check_stored(ds: h5py.Dataset, path: Path) -> None:
    """Refuse an array whose data is not in the file: declared only, in other files, or beyond memory."""
    if ds.is_virtual:
        raise FileFormatError(f"{ds.name} is a virtual dataset (it refers to other files)", path=path)
    dcpl = ds.id.get_create_plist()
    if dcpl.get_external_count() > 0:
        raise FileFormatError(f"{ds.name} keeps its data in external files", path=path)
    nbytes = int(ds.size) * ds.dtype.itemsize
    if nbytes == 0:
        return
    if nbytes > _memory_bytes():
        raise FileFormatError(
            f"{ds.name} declares shape {ds.shape} ({nbytes / 2**30:,.1f} GiB), more than this machine's memory", path=path
        )
    if nbytes > MAX_ARRAY_BYTES:
        raise FileFormatError(
            f"{ds.name} declares shape {ds.shape} ({nbytes / 2**30:,.1f} GiB), more than the {MAX_ARRAY_BYTES >> 30} GiB "
            "any array of a mocapdmp file may hold", path=path,
        )  # fmt: skip
    stored = ds.id.get_storage_size()
    if nbytes > (1 << 20) and nbytes > MAX_EXPANSION * stored:
        raise FileFormatError(
            f"{ds.name} declares {nbytes / 2**20:,.1f} MiB compressed into {stored:,} bytes, more than "
            f"{MAX_EXPANSION} times (real data compresses far less): refused before it is unpacked", path=path,
        )  # fmt: skip
    state = _reading.get()
    if state is not None:
        state.budget -= nbytes
        if state.budget < 0:
            raise FileFormatError(
                f"its arrays declare more data than {MAX_EXPANSION} times the file's size; refused at {ds.name}", path=path
            )
    if ds.chunks is not None:
        expected = math.prod(-(-s // c) for s, c in zip(ds.shape, ds.chunks))
        if ds.id.get_num_chunks() < expected:
            raise FileFormatError(f"{ds.name} declares shape {ds.shape} but holds the data of only part of it", path=path)
    elif ds.id.get_storage_size() < nbytes:
        raise FileFormatError(f"{ds.name} declares shape {ds.shape} but holds the data of only part of it", path=path)


def _read(ds: h5py.Dataset, path: Path) -> np.ndarray:
    try:
        return ds[()]
    except OSError as exc:
        detail = "its checksum does not match" if "filter" in str(exc) else f"HDF5: {quote(str(exc), 80)[1:-1]}"
        raise FileFormatError(f"damaged: {ds.name} cannot be read back ({detail}; the file changed after it was written)", path=path) from None
    except MemoryError:
        raise DataError(f"not enough memory to read {ds.name} (shape {ds.shape})", path=path) from None


def read_array(
    ds: h5py.Dataset,
    path: Path,
    *,
    kinds: str = "f",
    shape: Sequence[int | None] | None = None,
    ndim: int | None = None,
    finite: bool = False,
) -> np.ndarray:
    """An array checked before it is read.

    Parameters
    ----------
    kinds
        Accepted numpy dtype kinds (``f`` float, ``i``/``u`` integer, ``b`` bool).
    shape
        The expected shape; ``None`` for a free dimension.
    ndim
        The expected number of dimensions (implied by ``shape``).
    finite
        Refuse NaN and infinite values; by default only infinite ones are refused.
    """
    if ds.dtype.kind not in kinds or ds.dtype.fields is not None or ds.dtype.subdtype is not None:
        raise FileFormatError(f"{ds.name} should hold {_kind_names(kinds)}, got {ds.dtype}", path=path)
    want_ndim = len(shape) if shape is not None else ndim
    if want_ndim is not None and ds.ndim != want_ndim:
        raise FileFormatError(f"{ds.name} should have {want_ndim} dimension(s), got shape {ds.shape}", path=path)
    if shape is not None:
        for got, want in zip(ds.shape, shape):
            if want is not None and got != want:
                expected = "(" + ", ".join("n" if w is None else str(w) for w in shape) + ("," if len(shape) == 1 else "") + ")"
                raise FileFormatError(f"{ds.name} should have shape {expected}, got {ds.shape}", path=path)
    check_stored(ds, path)
    value = np.asarray(_read(ds, path))
    if "sha256" in attrs_of(ds, path):
        _check_digest(ds, array_digest(value), path)
    if value.dtype.kind == "f":
        bad = ~np.isfinite(value) if finite else np.isinf(value)
        if bad.any():
            raise FileFormatError(f"{ds.name} holds {'non-finite' if finite else 'infinite'} values", path=path)
    return value


def _kind_names(kinds: str) -> str:
    names = {"f": "floating-point numbers", "i": "integers", "u": "integers", "b": "booleans"}
    return " or ".join(dict.fromkeys(names[k] for k in kinds))


def array_digest(values: np.ndarray) -> str:
    """SHA-256 of an array's values as little-endian bytes in C order (what ``read_array`` checks)."""
    values = np.asarray(values)
    return hashlib.sha256(np.ascontiguousarray(values, dtype=values.dtype.newbyteorder("<")).tobytes()).hexdigest()


def write_array(g: h5py.Group, name: str, value: np.ndarray, **options: Any) -> h5py.Dataset:
    """A numeric array with HDF5's Fletcher-32 filter and the SHA-256 of its bytes (see the module docstring)."""
    value = np.asarray(value)
    if value.nbytes > MAX_ARRAY_BYTES:  # the readers would refuse it
        raise DataError(f"{_join(g.name, name)}: {value.nbytes / 2**30:,.1f} GiB, more than the {MAX_ARRAY_BYTES >> 30} GiB an array may hold")
    ds = g.create_dataset(name, data=value, fletcher32=value.ndim > 0, **options)
    set_attrs(ds, {"sha256": array_digest(value)})
    return ds


def _text_digest(items: Sequence[str]) -> str:
    return hashlib.sha256("\0".join(items).encode("utf-8", "surrogateescape")).hexdigest()


def write_strings(g: h5py.Group, name: str, values: Sequence[str]) -> h5py.Dataset:
    """A 1-D text array with the SHA-256 of its text (HDF5 cannot checksum variable-length strings)."""
    items = [str(v) for v in values]
    if sum(len(s) for s in items) > _MAX_TEXT_BYTES:  # the readers would refuse it
        raise DataError(f"{_join(g.name, name)}: more than {_MAX_TEXT_BYTES >> 20} MiB of text, more than any mocapdmp file holds")
    ds = g.create_dataset(name, data=np.array(items, dtype=object), dtype=_STR)
    set_attrs(ds, {"sha256": _text_digest(items)})
    return ds


def write_text(g: h5py.Group, name: str, text: str, /, **attrs: Any) -> h5py.Dataset:
    """One text with the SHA-256 of its bytes (and ``attrs``)."""
    raw = encode_text(text)
    if len(raw) > _MAX_TEXT_BYTES:  # the readers would refuse it
        raise DataError(f"{_join(g.name, name)}: more than {_MAX_TEXT_BYTES >> 20} MiB of text, more than any mocapdmp file holds")
    try:
        raw.decode("utf-8")  # stored as text where it is text, so h5dump shows it
        ds = g.create_dataset(name, data=text, dtype=_STR)
    except UnicodeDecodeError:
        ds = g.create_dataset(name, data=np.void(raw))
    set_attrs(ds, {"sha256": hashlib.sha256(raw).hexdigest(), **attrs})
    return ds


def _check_digest(ds: h5py.Dataset, digest: str, path: Path) -> None:
    stored = _text_attr(ds, "sha256", path, required=False)
    if stored is not None and stored != digest:
        raise FileFormatError(f"damaged: {ds.name} does not match its SHA-256 (the file changed after it was written)", path=path)


def read_strings(ds: h5py.Dataset, path: Path, *, length: int | None = None) -> tuple[str, ...]:
    """A 1-D text array, checked (type, length, size, digest)."""
    if h5py.check_string_dtype(ds.dtype) is None and ds.dtype.kind not in "SO":
        raise FileFormatError(f"{ds.name} should hold text, got {ds.dtype}", path=path)
    if ds.ndim != 1:
        raise FileFormatError(f"{ds.name} should be a 1-D list of names, got shape {ds.shape}", path=path)
    if length is not None and ds.shape[0] != length:
        raise FileFormatError(f"{ds.name} should hold {length} names, got {ds.shape[0]}", path=path)
    check_stored(ds, path)
    raw = _read(ds, path)
    items = tuple(s.decode("utf-8", "surrogateescape") if isinstance(s, bytes) else str(s) for s in raw)
    if sum(len(s) for s in items) > _MAX_TEXT_BYTES:
        raise FileFormatError(f"{ds.name} holds more text than any mocapdmp file would", path=path)
    _check_digest(ds, _text_digest(items), path)
    return items


def read_text(ds: h5py.Dataset, path: Path) -> str:
    """One text (a scalar string, or opaque bytes), checked."""
    if ds.shape != ():
        raise FileFormatError(f"{ds.name} should be one text, got shape {ds.shape}", path=path)
    if h5py.check_string_dtype(ds.dtype) is None and ds.dtype.kind != "V":
        raise FileFormatError(f"{ds.name} should hold text, got {ds.dtype}", path=path)
    check_stored(ds, path)
    raw = _read(ds, path)
    if isinstance(raw, np.void):
        data = raw.tobytes()
    elif isinstance(raw, bytes):
        data = raw
    else:
        data = encode_text(str(raw))
    if len(data) > _MAX_TEXT_BYTES:
        raise FileFormatError(f"{ds.name} holds more text than any mocapdmp file would", path=path)
    _check_digest(ds, hashlib.sha256(data).hexdigest(), path)
    return decode_text(data, path=f"{path}:{ds.name}", kind="text") if data else ""


# --- skeletons and motions --------------------------------------------------------


def write_skeleton(f: h5py.File, skeleton: Skeleton) -> None:
    """Store the skeleton: its original ASF or BVH header text and a parsed table for other tools."""
    g = f.require_group("skeleton")
    attrs: dict[str, Any] = {
        "kind": skeleton.kind, "name": skeleton.name, "angle_unit": skeleton.units.angle,
        "length_unit": skeleton.units.length, "mass_unit": skeleton.units.mass,
    }  # fmt: skip
    if skeleton.is_bvh:
        attrs.update(length_name=skeleton.units.length_name, metres_per_unit=float(skeleton.metres_per_unit),
                     up_axis=skeleton.up_axis)  # fmt: skip
    set_attrs(g, attrs)
    if skeleton.is_bvh:
        _write_bvh_skeleton(g, skeleton)
        return
    write_text(g, "asf", skeleton.asf_text)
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
    g.create_dataset("bones", data=table, fletcher32=table.size > 0)


def _write_bvh_skeleton(g: h5py.Group, skeleton: Skeleton) -> None:
    from .bvh import format_bvh_hierarchy

    write_text(g, "bvh", format_bvh_hierarchy(skeleton))
    width = max([len(j.name.encode()) for j in skeleton.joints] + [1])
    table = np.array(
        [
            (j.name.encode(), (j.parent or "").encode(), j.offset, " ".join(j.channels).encode(), j.end_site)
            for j in skeleton.joints
        ],
        dtype=[
            ("name", f"S{width}"),
            ("parent", f"S{width}"),
            ("offset", "f8", (3,)),
            ("channels", "S72"),
            ("end_site", "?"),
        ],
    )
    g.create_dataset("joints", data=table, fletcher32=table.size > 0)


def file_schema(f: h5py.File) -> int:
    """The schema version of an open file (checked by :func:`check_header`)."""
    return int(attrs_of(f, Path(f.filename))["schema_version"])


def skeleton_kind(g: h5py.Group, path: Path, version: int) -> str:
    """``asf`` or ``bvh``: the ``kind`` attribute, which schema 1 files lack (their skeletons are ASF)."""
    if version < 2:
        return "asf"
    kind = _text_attr(g, "kind", path)
    if kind not in SKELETON_KINDS:
        raise FileFormatError(f"{g.name} attribute 'kind' should be {' or '.join(SKELETON_KINDS)}, got {quote(kind or '')}", path=path)
    return str(kind)


def read_skeleton(f: h5py.File, path: Path) -> Skeleton:
    """The skeleton of a file, parsed from its ASF or BVH text (so every reader's check applies)."""
    g = member(f, "skeleton", path, kind=h5py.Group)
    assert g is not None
    if skeleton_kind(g, path, file_schema(f)) == "bvh":
        ds = member(g, "bvh", path)
        assert isinstance(ds, h5py.Dataset)
        return _bvh_skeleton(read_text(ds, path), g, _text_attr(g, "name", path) or "bvh", path)
    ds = member(g, "asf", path)
    assert isinstance(ds, h5py.Dataset)
    text = read_text(ds, path)
    return parse_asf(text, path=f"{path}:/skeleton/asf")


def _bvh_skeleton(text: str, units: h5py.Group, name: str, path: Path, where: str = "/skeleton/bvh") -> Skeleton:
    """A BVH header stored in a file, with the length unit and up axis of the group ``units``."""
    from .bvh import parse_bvh_hierarchy

    metres = _number_attr(units, "metres_per_unit", path, positive=True)
    up = _text_attr(units, "up_axis", path)
    try:
        return parse_bvh_hierarchy(text, path=f"{path}:{where}", name=name, length_unit=metres, up_axis=up or "")
    except ConfigError as exc:
        raise FileFormatError(f"{units.name}: {exc.message}", path=path) from None


def _own_header(motion: Motion, skeleton: Skeleton | None) -> str | None:
    """The BVH header text to store with a motion: its own, where it differs from the file skeleton's."""
    if skeleton is None or not motion.skeleton.is_bvh:
        return None
    from .bvh import format_bvh_hierarchy

    text = format_bvh_hierarchy(motion.skeleton)
    return text if text != format_bvh_hierarchy(skeleton) else None


def write_motion(f: h5py.File, motion: Motion, group: str = "motions", *, skeleton: Skeleton | None = None) -> None:
    """Store one motion under ``/<group>/<name>``.

    ``skeleton`` is the file's: a BVH motion whose header differs from it
    keeps its own (``/motions/<name>/skeleton``).
    """
    check_motion_name(motion.name)
    check_label(motion.label)
    if motion.n_frames == 0:
        raise DataError(f"motion {motion.name!r} has no frames; there is nothing to store")
    if np.isinf(motion.values).any():
        raise DataError(f"motion {motion.name!r} holds infinite values; NaN marks a missing value, infinity nothing")
    problem = motion_problem(motion.values, motion.channels, motion.skeleton)
    if problem is not None:  # the readers would refuse it
        raise DataError(f"motion {motion.name!r}, {problem}; not written")
    parent = f[group] if group in f else f.create_group(group, track_order=True)
    g = parent.create_group(motion.name)
    n_frames, n_channels = motion.values.shape
    # uncompressed: gzip (level 1, shuffled) wrote a 28 MB AMC's values 9x slower for 38% fewer bytes
    write_array(g, "values", motion.values, chunks=(max(1, min(n_frames, 512)), max(1, n_channels)))
    write_strings(g, "channels", motion.channels)
    set_attrs(g, {
        "fps": float(motion.fps), "label": motion.label or "", "source": motion.source or "",
        "source_sha256": motion.source_sha256 or "", "angle_unit": motion.skeleton.units.angle,
    })  # fmt: skip
    header = _own_header(motion, skeleton)
    if header is not None:
        write_text(g, "skeleton", header, name=motion.skeleton.name)


def read_motion(g: h5py.Group, skeleton: Skeleton, path: Path) -> Motion:
    """One motion group, checked against the schema and the skeleton."""
    name = g.name.rsplit("/", 1)[-1]
    _check_stored_name(name, path)
    skeleton = _motion_skeleton(g, skeleton, path)
    values_ds = member(g, "values", path)
    channels_ds = member(g, "channels", path)
    assert isinstance(values_ds, h5py.Dataset) and isinstance(channels_ds, h5py.Dataset)
    if values_ds.ndim != 2:
        raise FileFormatError(f"{values_ds.name} should have 2 dimensions (frames, channels), got shape {values_ds.shape}", path=path)
    channels = read_strings(channels_ds, path, length=values_ds.shape[1])
    index = skeleton.channel_index
    unknown = [c for c in channels if c not in index]
    if unknown:
        raise FileFormatError(f"{channels_ds.name} names {quote(unknown[0])}, which is no channel of the file's skeleton", path=path)
    fps = _number_attr(g, "fps", path, positive=True)
    unit = _text_attr(g, "angle_unit", path, required=False, default=skeleton.units.angle)
    if unit != skeleton.units.angle:
        raise FileFormatError(f"motion {g.name} is in {quote(unit or '')}, its skeleton in {skeleton.units.angle}", path=path)
    label = _text_attr(g, "label", path, required=False, default="")
    try:
        check_label(label or None)
    except MocapDmpError as exc:
        raise FileFormatError(f"motion {g.name}: {exc.message}", path=path) from None
    source = _text_attr(g, "source", path, required=False, default="")
    sha = _text_attr(g, "source_sha256", path, required=False, default="")
    values = read_array(values_ds, path, kinds="f", ndim=2)
    problem = motion_problem(values, channels, skeleton)
    if problem is not None:
        raise FileFormatError(f"motion {g.name}, {problem}", path=path)
    try:
        return Motion(
            values=values, channels=channels, fps=fps, skeleton=skeleton, name=name,
            label=label or None, source=source or None, source_sha256=sha or None,
        )  # fmt: skip
    except MocapDmpError as exc:
        message = exc.message.removeprefix(f"motion {name!r}: ")
        raise FileFormatError(f"motion {g.name}: {message}", path=path) from None


def _check_stored_name(name: str, path: Path) -> None:
    try:
        check_motion_name(name)
    except MocapDmpError as exc:
        raise FileFormatError(f"a stored motion: {exc.message}", path=path) from None


def _motion_skeleton(g: h5py.Group, skeleton: Skeleton, path: Path) -> Skeleton:
    """The skeleton of a stored motion: its own BVH header if it has one, else the file's."""
    own = member(g, "skeleton", path, required=False)
    if own is None:
        return skeleton
    if not skeleton.is_bvh:
        raise FileFormatError(f"{g.name} has a skeleton of its own, but the file's skeleton is an ASF one", path=path)
    assert isinstance(own, h5py.Dataset)
    root = member(g.file, "skeleton", path, kind=h5py.Group)
    assert isinstance(root, h5py.Group)
    name = _text_attr(own, "name", path, required=False, default=skeleton.name) or skeleton.name
    sk = _bvh_skeleton(read_text(own, path), root, name, path, where=own.name)
    if not sk.same_structure(skeleton):
        raise FileFormatError(f"{own.name} has other joints or channels than /skeleton/bvh", path=path)
    return sk


def read_motions(f: h5py.File, path: Path, group: str = "motions") -> Dataset:
    skeleton = read_skeleton(f, path)
    motions = []
    parent = member(f, group, path, kind=h5py.Group, required=False)
    if parent is not None:
        for name in parent:
            _check_stored_name(name, path)  # before it is quoted in any message
            g = member(parent, name, path, kind=h5py.Group)
            assert isinstance(g, h5py.Group)
            motions.append(read_motion(g, skeleton, path))
    try:
        return Dataset(skeleton=skeleton, motions=tuple(motions))
    except MocapDmpError as exc:
        raise FileFormatError(exc.message, path=path) from None


def skeleton_difference(a: Skeleton, b: Skeleton) -> str | None:
    """How skeleton ``b`` differs from ``a`` (units, root, bones, lengths, hierarchy), or ``None``.

    Names, version and documentation may differ; numbers are compared to the
    six significant digits ASF files carry.
    """
    close = lambda x, y: all(math.isclose(p, q, rel_tol=1e-6, abs_tol=1e-9) for p, q in zip(x, y))  # noqa: E731
    if a.kind != b.kind:
        return f"the skeletons are of different kinds ({a.kind.upper()} here, {b.kind.upper()} there)"
    if a.is_bvh:
        return _bvh_difference(a, b, close)
    if a.units.angle != b.units.angle or not close((a.units.length, a.units.mass), (b.units.length, b.units.mass)):
        return f"units differ (length {a.units.length:g} {a.units.angle} here, {b.units.length:g} {b.units.angle} there)"
    if a.root.order != b.root.order or a.root.axis != b.root.axis:
        return "the root's channel order or axis differs"
    if not close(a.root.position + a.root.orientation, b.root.position + b.root.orientation):
        return "the root's rest position or orientation differs"
    if a.bone_names != b.bone_names:
        return f"bones differ ({', '.join(sorted(set(a.bone_names) ^ set(b.bone_names))[:4]) or 'order'})"
    for x, y in zip(a.bones, b.bones):
        if x.dof != y.dof or x.axis_order != y.axis_order:
            return f"bone {x.name!r} has other dof or axis order"
        if not close((x.length,), (y.length,)):
            return f"bone {x.name!r} is {x.length:g} long here, {y.length:g} there"
        if not close(x.direction + x.axis, y.direction + y.axis):
            return f"bone {x.name!r} points another way"
    if a.hierarchy != b.hierarchy:
        return "the hierarchy differs"
    return None


def _bvh_difference(a: Skeleton, b: Skeleton, close: Callable[[Sequence[float], Sequence[float]], bool]) -> str | None:
    """How BVH skeleton ``b`` differs from ``a``; OFFSETs may differ (each motion keeps its header)."""
    if a.up_axis != b.up_axis:
        return f"the up axis differs ({a.up_axis} here, {b.up_axis} there)"
    if not close((a.metres_per_unit,), (b.metres_per_unit,)):
        return f"the length unit differs ({a.metres_per_unit:g} m here, {b.metres_per_unit:g} m there)"
    names_a = [j.name for j in a.joints]
    names_b = [j.name for j in b.joints]
    if names_a != names_b:
        return f"joints differ ({', '.join(sorted(set(names_a) ^ set(names_b))[:4]) or 'order'})"
    for x, y in zip(a.joints, b.joints):
        if x.parent != y.parent:
            return f"joint {x.name!r} has another parent"
        if x.channels != y.channels:
            return f"joint {x.name!r} has other channels ({' '.join(x.channels)} here, {' '.join(y.channels)} there)"
    return None


def _check_same_skeleton(stored: Skeleton, motions: Sequence[Motion], path: Path) -> None:
    for m in motions:
        diff = skeleton_difference(stored, m.skeleton)
        if diff is not None:
            raise SkeletonMismatchError(
                f"holds motions on another skeleton than that of motion {m.name!r}: {diff}; put it in another file", path=path
            )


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
            "format": _text_attr(f, "format", p),
            "schema_version": file_schema(f),
            "created_by": _text_attr(f, "created_by", p, required=False, default=""),
        }


def write_dataset(path: str | PathLike[str], dataset: Dataset, *, force: bool = False) -> Path:
    """Write a new dataset file atomically; refuse to replace one without ``force``."""
    p = Path(path)
    _check_same_skeleton(dataset.skeleton, dataset.motions, p)
    with atomic_path(p, force=force) as tmp:
        _write_new(tmp, dataset, p)
    return p


def _write_new(tmp: Path, dataset: Dataset, shown: Path) -> None:
    with new_file(tmp, shown=shown) as f:
        write_header(f, DATASET_FORMAT, DATASET_SCHEMA)
        write_skeleton(f, dataset.skeleton)
        f.create_group("motions", track_order=True)
        for m in dataset.motions:
            write_motion(f, m, skeleton=dataset.skeleton)


def add_motions(path: str | PathLike[str], motions: Sequence[Motion], *, force: bool = False) -> Path:
    """Add motions to a dataset file, creating it if needed.

    The file is changed atomically (a copy is edited, then renamed over it),
    by one writer at a time: the file is read again once this writer holds
    its lock, so concurrent imports into one file all arrive. A motion whose
    name is already in the file is an error, unless ``force`` replaces it.
    The motions must be on the file's skeleton (same bones, lengths,
    directions and units).
    """
    if not motions:
        raise DataError("no motions to add")
    p = Path(path)
    skeleton = motions[0].skeleton
    Dataset(skeleton=skeleton, motions=tuple(motions))  # names unique, one skeleton
    _check_same_skeleton(skeleton, motions, p)
    with writer_lock(p):
        if not p.exists():  # (a link to nowhere: the file it names is made)
            with atomic_path(p) as tmp:
                _write_new(tmp, Dataset(skeleton=skeleton, motions=tuple(motions)), p)
            return p
        with open_file(p, [DATASET_FORMAT], {DATASET_FORMAT: DATASET_SCHEMA}) as f:
            version = file_schema(f)
            stored = read_skeleton(f, p)
            group = member(f, "motions", p, kind=h5py.Group, required=False)
            existing = set(group) if group is not None else set()
        _check_same_skeleton(stored, motions, p)
        clash = sorted(existing & {m.name for m in motions})
        if clash and not force:
            raise OutputExistsError(
                f"already holds motion {clash[0]!r}; pass --force to replace it or --name to choose another", path=p
            )
        with atomic_path(p, force=True) as tmp:  # under the lock held above: the file read is the file edited
            with new_file(tmp, base=p, shown=p) as f:
                sealed = ATTRS_DIGEST in f.attrs
                upgrade(f, DATASET_FORMAT, version, DATASET_SCHEMA)
                parent = f.require_group("motions")
                for m in motions:
                    if m.name in parent:
                        del parent[m.name]
                    write_motion(f, m, skeleton=stored)  # each new motion sealed; the others keep their digests
                f.attrs["created_by"] = CREATED_BY
                if sealed:  # an old file without digests stays one, its root unsealed
                    seal(f)
    return p
