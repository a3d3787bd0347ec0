"""Read and write Acclaim motion (AMC) files.

An AMC file lists, for every frame, a frame number line and one line per
bone with that bone's dof values. It does not record its frame rate, so
``fps`` is a required argument here.

Reading is vectorised: the body is split into tokens once and checked
frame by frame with numpy against the layout of the first frame (same bone
order, same token count, frame numbers increasing by one). Any file that
does not fit that layout exactly, or that has an error, goes through the
strict line-by-line parser, which accepts bones in any order and reports
the first error with its line number.
"""

from __future__ import annotations

import hashlib
import warnings
from collections.abc import Sequence
from os import PathLike
from pathlib import Path

import numpy as np

from .. import __version__
from ..core.errors import DataError, ParseError, SkeletonMismatchError
from ..core.motion import Motion
from ..core.skeleton import Skeleton
from ._text import decode_text, encode_text, read_bytes
from .atomic import atomic_write_bytes

CMU_BONE_ORDER: tuple[str, ...] = (
    "root", "lowerback", "upperback", "thorax", "lowerneck", "upperneck", "head",
    "rclavicle", "rhumerus", "rradius", "rwrist", "rhand", "rfingers", "rthumb",
    "lclavicle", "lhumerus", "lradius", "lwrist", "lhand", "lfingers", "lthumb",
    "rfemur", "rtibia", "rfoot", "rtoes", "lfemur", "ltibia", "lfoot", "ltoes",
)  # fmt: skip
"""The bone order of the frames in the CMU database's AMC files."""


def read_amc(
    path: str | PathLike[str],
    skeleton: Skeleton,
    *,
    fps: float,
    name: str | None = None,
    label: str | None = None,
) -> Motion:
    """Read an AMC file on ``skeleton``.

    Parameters
    ----------
    path
        The AMC file.
    skeleton
        The skeleton its bones belong to (from :func:`mocapdmp.io.read_asf`).
    fps
        Its frame rate. AMC files do not store it; CMU files are 120 fps.
    name
        The motion's name; default the file's stem (``35_01``).
    label
        The movement (``walk``, ``run``), if known.

    Returns
    -------
    Motion
        Every channel of the skeleton, values in the skeleton's angle unit.

    Raises
    ------
    ParseError, SkeletonMismatchError
        With the file and the line of the first problem.
    """
    p = Path(path)
    data = read_bytes(p)
    motion = parse_amc(data, skeleton, fps=fps, path=str(p), name=name or p.stem, label=label)
    return motion.replace(source=str(p), source_sha256=hashlib.sha256(data).hexdigest())


def parse_amc(
    data: bytes | str,
    skeleton: Skeleton,
    *,
    fps: float,
    path: str = "<string>",
    name: str = "motion",
    label: str | None = None,
    strict_lines: bool = False,
) -> Motion:
    """Parse AMC bytes or text (see :func:`read_amc`).

    ``strict_lines`` forces the line-by-line parser (the reference the fast
    path is tested and benchmarked against).
    """
    raw = data if isinstance(data, bytes) else encode_text(data)
    head_text = decode_text(raw[:_HEADER_BYTES], path=path, kind="AMC")
    if b"\x00" in raw:
        decode_text(raw, path=path, kind="AMC")  # raises with the line of the NUL byte
    layout = _Layout(skeleton)
    values = None
    unit = "deg"
    if not strict_lines:
        found = _header_offset(head_text)
        if found is not None:
            offset, unit = found
            values = _parse_fast(raw, offset, layout)
    if values is None:
        lines = decode_text(raw, path=path, kind="AMC").splitlines()
        body_line, unit = _parse_header(lines, path)
        values = _parse_lines(lines, body_line, layout, path)
    if unit == "rad" and skeleton.units.angle == "deg":
        values[:, layout.rotation] = np.degrees(values[:, layout.rotation])
    elif unit == "deg" and skeleton.units.angle == "rad":
        values[:, layout.rotation] = np.radians(values[:, layout.rotation])
    return Motion(values=values, channels=skeleton.channels, fps=fps, skeleton=skeleton, name=name, label=label)


_HEADER_BYTES = 1 << 16


class _Layout:
    """What every frame must hold: the bones with dof and their columns."""

    def __init__(self, skeleton: Skeleton) -> None:
        self.skeleton = skeleton
        self.columns: dict[str, np.ndarray] = {}
        col = 0
        for bone in ("root", *skeleton.bone_names):
            n = len(skeleton.dof_of(bone))
            self.columns[bone] = np.arange(col, col + n)
            col += n
        self.n_channels = col
        self.required = [b for b, c in self.columns.items() if len(c)]
        self.rotation = np.array(skeleton.rotation_mask, dtype=bool)


def _parse_header(lines: list[str], path: str) -> tuple[int, str]:
    unit = "deg"
    for i, raw in enumerate(lines):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if line.startswith(":"):
            key = line[1:].split()[0].upper() if len(line) > 1 else ""
            if key == "RADIANS":
                unit = "rad"
            elif key == "DEGREES":
                unit = "deg"
            continue
        if _is_frame_number(line):
            return i, unit
        raise ParseError(f"expected a frame number after the header, got {line[:40]!r}", path=path, line=i + 1)
    raise ParseError("no frames: expected a frame number after the header", path=path, line=len(lines))


def _is_frame_number(line: str) -> bool:
    return line.isdigit()


def _header_offset(head_text: str) -> tuple[int, str] | None:
    """Byte offset of the first frame-number line and the angle unit, from the file's start."""
    lines = head_text.split("\n")
    try:
        body_line, unit = _parse_header([ln.rstrip("\r") for ln in lines[:-1]], "<header>")
    except ParseError:
        return None
    offset = sum(len(encode_text(ln)) + 1 for ln in lines[:body_line])
    return offset, unit


def _parse_fast(raw: bytes, offset: int, layout: _Layout) -> np.ndarray | None:
    """The vectorised parser; ``None`` where the file is not of the regular layout.

    It checks everything the strict parser checks, with numpy over the bytes:
    every frame has the first frame's lines, each line starts with the same
    bone name and holds the same number of tokens, every value parses, and
    frame numbers increase by one. Anything else (comments or blank lines
    between frames, bones in another order, any error) returns ``None``.
    """
    # layout of the first frame, from the decoded header region
    first = raw[offset : offset + _HEADER_BYTES].decode("utf-8", "surrogateescape").split("\n")
    order: list[str] = []
    for line in first[1:-1]:
        tokens = line.split()
        if not tokens or _is_frame_number(tokens[0]):
            break
        if tokens[0] not in layout.columns or tokens[0] in order or line[0].isspace():
            return None
        if len(tokens) - 1 != len(layout.columns[tokens[0]]):
            return None
        order.append(tokens[0])
    else:
        return None  # a single frame, or a first frame longer than the header region
    if sorted(order) != sorted(layout.required):
        return None
    widths = [1 + len(layout.columns[b]) for b in order]
    lines_per_frame = 1 + len(order)
    per_frame = 1 + sum(widths) - len(order)  # numbers per frame: frame number + values

    buf = np.frombuffer(raw, dtype=np.uint8, offset=offset)
    end = buf.size
    while end and buf[end - 1] <= 32:  # trailing whitespace
        end -= 1
    buf = buf[:end]
    if not end or ((buf == ord("#")) | (buf == ord(":"))).any():
        return None
    newlines = np.flatnonzero(buf == ord("\n"))
    n_lines = newlines.size + 1
    if n_lines % lines_per_frame:
        return None
    n_frames = n_lines // lines_per_frame
    starts = np.concatenate(([0], newlines + 1))

    # tokens per line: a token starts where a non-blank byte follows a blank one
    blank = buf <= 32
    token_start = np.flatnonzero(~blank[1:] & blank[:-1]) + 1
    if not blank[0]:
        token_start = np.concatenate(([0], token_start))
    before_line = np.searchsorted(token_start, np.concatenate((starts, [end])))
    counts = np.diff(before_line).reshape(n_frames, lines_per_frame)
    if not (counts == np.array([1, *widths])).all():
        return None

    # bone names at the start of their lines: check, then blank them out
    work = buf.copy()
    line_starts = starts.reshape(n_frames, lines_per_frame)
    for j, bone in enumerate(order, start=1):
        name = np.frombuffer(bone.encode("ascii") + b" ", dtype=np.uint8)
        where = line_starts[:, j][:, None] + np.arange(name.size)
        got = work[where]
        if not ((got[:, :-1] == name[:-1]).all() and (got[:, -1] <= 32).all()):
            return None
        work[where[:, :-1]] = ord(" ")
    if not (work[line_starts[:, 0]] - ord("0") < 10).all():
        return None  # frame-number lines must start with a digit
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            flat = np.fromstring(work.tobytes(), dtype=np.float64, sep=" ")
        except (ValueError, DeprecationWarning):
            return None
    if flat.size != n_frames * per_frame:
        return None
    grid = flat.reshape(n_frames, per_frame)
    numbers = grid[:, 0]
    if not (np.isfinite(numbers).all() and (numbers == np.round(numbers)).all()):
        return None
    if n_frames > 1 and not (np.diff(numbers) == 1).all():
        return None
    target = np.concatenate([layout.columns[b] for b in order])
    values = np.empty((n_frames, layout.n_channels), dtype=np.float64)
    values[:, target] = grid[:, 1:]
    return values


def _parse_lines(lines: Sequence[str], body_line: int, layout: _Layout, path: str) -> np.ndarray:
    """The strict line-by-line parser; bones in any order; errors name the line."""
    rows: list[np.ndarray] = []
    row: np.ndarray | None = None
    seen: set[str] = set()
    frame_number = -1
    frame_line = 0
    valid_bones = layout.columns

    def finish(at_line: int) -> None:
        missing = [b for b in layout.required if b not in seen]
        if missing:
            raise ParseError(
                f"frame {frame_number} (line {frame_line}) lacks bone"
                f"{'s' if len(missing) > 1 else ''} {', '.join(missing)}: expected every bone with dof once per frame"
                + (" (truncated file?)" if at_line >= len(lines) else ""),
                path=path,
                line=at_line,
            )

    for i in range(body_line, len(lines)):
        number = i + 1
        line = lines[i].strip()
        if not line or line.startswith("#"):
            continue
        tokens = line.split()
        head = tokens[0]
        if _is_frame_number(head) and len(tokens) == 1:
            if row is not None:
                finish(number)
                rows.append(row)
            value = int(head)
            if frame_number >= 0 and value != frame_number + 1:
                raise ParseError(
                    f"frame number {value}: expected {frame_number + 1} (frame numbers increase by one)",
                    path=path,
                    line=number,
                )
            frame_number, frame_line = value, number
            row = np.full(layout.n_channels, np.nan)
            seen = set()
            continue
        if row is None:
            raise ParseError(f"expected a frame number, got {line[:40]!r}", path=path, line=number)
        if head not in valid_bones:
            if _looks_numeric(head):
                raise ParseError(f"expected a bone name or frame number, got {head!r}", path=path, line=number)
            raise SkeletonMismatchError(
                f"bone {head!r} is not in the skeleton {layout.skeleton.name!r}: the AMC does not match the ASF",
                path=path,
                line=number,
            )
        if head in seen:
            raise ParseError(f"bone {head!r} appears twice in frame {frame_number}", path=path, line=number)
        cols = valid_bones[head]
        if len(tokens) - 1 != len(cols):
            dof = " ".join(layout.skeleton.dof_of(head))
            raise SkeletonMismatchError(
                f"bone {head!r} has {len(tokens) - 1} values, expected {len(cols)} ({dof or 'no dof'})",
                path=path,
                line=number,
            )
        for k, token in enumerate(tokens[1:]):
            try:
                row[cols[k]] = float(token)
            except ValueError:
                raise ParseError(
                    f"expected a number for {head}.{layout.skeleton.dof_of(head)[k]}, got {token!r}",
                    path=path,
                    line=number,
                ) from None
        seen.add(head)
    if row is None:
        raise ParseError("no frames", path=path, line=len(lines))
    finish(len(lines))
    rows.append(row)
    return np.vstack(rows)


def _looks_numeric(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def bone_write_order(skeleton: Skeleton) -> tuple[str, ...]:
    """Bones with dof in the order frames list them: CMU's order, then any others in ASF order."""
    with_dof = [b for b in ("root", *skeleton.bone_names) if skeleton.dof_of(b)]
    cmu = [b for b in CMU_BONE_ORDER if b in with_dof]
    return tuple(cmu + [b for b in with_dof if b not in cmu])


def format_amc(motion: Motion) -> str:
    """AMC text of a complete motion: header, frames from 1, 6 significant digits, degrees."""
    skeleton = motion.skeleton
    if not motion.is_complete:
        missing = [c for c in skeleton.channels if c not in motion.channels]
        raise DataError(
            f"motion {motion.name!r} lacks {len(missing)} channels of its skeleton "
            f"(e.g. {', '.join(missing[:4])}); complete it before writing an AMC"
        )
    values = np.array(motion.values, dtype=np.float64)
    if skeleton.units.angle == "rad":
        rot = np.array(skeleton.rotation_mask, dtype=bool)
        values[:, rot] = np.degrees(values[:, rot])
    layout = _Layout(skeleton)
    order = bone_write_order(skeleton)
    columns = np.concatenate([layout.columns[b] for b in order])
    template = "".join(f"{b}{' %.6g' * len(layout.columns[b])}\n" for b in order)
    ordered = values[:, columns]
    parts = [f"# AMC written by mocapdmp {__version__} ({motion.name}, {motion.fps:g} fps)\n:FULLY-SPECIFIED\n:DEGREES\n"]
    for k in range(ordered.shape[0]):
        parts.append(f"{k + 1}\n")
        parts.append(template % tuple(ordered[k].tolist()))
    return "".join(parts)


def write_amc(motion: Motion, path: str | PathLike[str], *, force: bool = False) -> Path:
    """Write ``motion`` as an AMC file, atomically; refuse to overwrite without ``force``."""
    if motion.n_frames == 0:
        raise DataError(f"motion {motion.name!r} has no frames")
    if np.isinf(motion.values).any():
        raise DataError(f"motion {motion.name!r} holds infinite values; an AMC file cannot carry them")
    return atomic_write_bytes(Path(path), format_amc(motion).encode("ascii"), force=force)
