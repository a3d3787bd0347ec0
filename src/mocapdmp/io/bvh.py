"""BVH (Biovision hierarchy) files: write a motion for Blender and other tools, and read them back.

Blender imports BVH out of the box, while its old ASF/AMC add-on no longer
runs on current Blender. The conversion keeps the joint positions of the
ASF/AMC forward kinematics exactly (to the printed precision):

- every ASF bone becomes a BVH joint at the bone's *start* (its parent's
  end); its OFFSET is the parent bone's vector (``direction * length``,
  zero under the root) and a leaf bone ends in an End Site at its own
  vector;
- the rest pose is axis-aligned, so each joint's rotation channels hold its
  rotation relative to its parent, ``C M C^-1`` in ASF terms;
- rotations are written as ``Zrotation Xrotation Yrotation``; the root
  also has ``Xposition Yposition Zposition``;
- ``Frame Time`` is ``1 / fps``; lengths are the ASF's unit times ``scale``.
"""

from __future__ import annotations

from dataclasses import dataclass
from os import PathLike
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..core.errors import DataError, ParseError
from ..core.kinematics import local_rotations
from ..core.motion import Motion
from ._text import read_text
from .atomic import atomic_write_bytes

BVH_ORDER = "ZXY"


def metres_per_unit(units_length: float) -> float:
    """Metres per ASF length unit: ASF values divided by ``length`` are inches (CMU: 0.45)."""
    return 0.0254 / units_length


def format_bvh(motion: Motion, *, scale: float = 1.0) -> str:
    """BVH text of a complete motion (see the module docstring)."""
    sk = motion.skeleton
    if not motion.is_complete:
        raise DataError(f"motion {motion.name!r} lacks channels of its skeleton; a BVH needs a complete motion")
    if not np.isfinite(motion.values).all():
        raise DataError(f"motion {motion.name!r} has missing values; fill them first (mocapdmp reconstruct)")
    names, local = local_rotations(motion)
    index = {n: i for i, n in enumerate(names)}
    children = sk.children
    lines = ["HIERARCHY"]

    def vec(name: str) -> np.ndarray:
        if name == "root":
            return np.zeros(3)
        b = sk.bone(name)
        return np.asarray(b.direction, dtype=np.float64) * b.length * scale

    def num(x: float) -> str:
        return f"{x:.9g}"

    channel_joints: list[str] = []

    def write(name: str, depth: int, offset: np.ndarray) -> None:
        pad = "\t" * depth
        head = "ROOT" if name == "root" else "JOINT"
        lines.append(f"{pad}{head} {name}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}\tOFFSET {' '.join(num(v) for v in offset)}")
        if name == "root":
            lines.append(f"{pad}\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation")
        else:
            lines.append(f"{pad}\tCHANNELS 3 Zrotation Xrotation Yrotation")
        channel_joints.append(name)
        kids = children.get(name, ())
        if kids:
            for kid in kids:
                write(kid, depth + 1, vec(name))
        else:
            lines.append(f"{pad}\tEnd Site")
            lines.append(f"{pad}\t{{")
            lines.append(f"{pad}\t\tOFFSET {' '.join(num(v) for v in vec(name))}")
            lines.append(f"{pad}\t}}")
        lines.append(f"{pad}}}")

    rest = np.asarray(sk.root.position, dtype=np.float64) * scale
    write("root", 0, rest)
    T = motion.n_frames
    columns = []
    trans = np.zeros((T, 3))
    for i, axis in enumerate("XYZ"):
        if f"root.T{axis}" in motion.channels:
            trans[:, i] = motion.column(f"root.T{axis}") * scale
    columns.append(trans)
    for name in channel_joints:
        R = local[:, index[name]]
        columns.append(Rotation.from_matrix(R).as_euler(BVH_ORDER, degrees=True))
    data = np.concatenate(columns, axis=1)
    lines += ["MOTION", f"Frames: {T}", f"Frame Time: {1.0 / motion.fps:.9g}"]
    lines += [" ".join(num(v) for v in row) for row in data]
    return "\n".join(lines) + "\n"


def write_bvh(motion: Motion, path: str | PathLike[str], *, scale: float = 1.0, force: bool = False) -> Path:
    """Write ``motion`` as BVH, atomically; refuse to overwrite without ``force``."""
    return atomic_write_bytes(Path(path), format_bvh(motion, scale=scale).encode("ascii"), force=force)


@dataclass(frozen=True)
class BVH:
    """A parsed BVH file.

    Attributes
    ----------
    joints : tuple of str
        Joint names in file order (End Sites are ``<parent>/end``).
    parents : tuple of int
    offsets : ndarray, shape (n_joints, 3)
    channels : tuple of tuple of str
        Each joint's channel names (empty for End Sites).
    frame_time : float
    motion : ndarray, shape (n_frames, n_channel_values)
    """

    joints: tuple[str, ...]
    parents: tuple[int, ...]
    offsets: np.ndarray
    channels: tuple[tuple[str, ...], ...]
    frame_time: float
    motion: np.ndarray

    def positions(self) -> np.ndarray:
        """Forward kinematics: every joint's (and End Site's) position, (n_frames, n_joints, 3)."""
        T = self.motion.shape[0]
        n = len(self.joints)
        pos = np.zeros((T, n, 3))
        rot = np.zeros((T, n, 3, 3))
        col = 0
        for j in range(n):
            chans = self.channels[j]
            p = self.parents[j]
            local = np.broadcast_to(np.eye(3), (T, 3, 3)).copy()
            trans = np.zeros((T, 3))
            rot_axes, rot_cols = "", []
            for c in chans:
                kind = c[1:].lower()
                if kind == "position":
                    trans[:, "XYZ".index(c[0].upper())] = self.motion[:, col]
                else:
                    rot_axes += c[0].upper()
                    rot_cols.append(col)
                col += 1
            if rot_axes:
                local = Rotation.from_euler(rot_axes, self.motion[:, rot_cols], degrees=True).as_matrix()
            if p < 0:
                pos[:, j] = self.offsets[j] + trans
                rot[:, j] = local
            else:
                pos[:, j] = pos[:, p] + np.einsum("tij,j->ti", rot[:, p], self.offsets[j]) + trans
                rot[:, j] = rot[:, p] @ local
        return pos


def read_bvh(path: str | PathLike[str]) -> BVH:
    """Read a BVH file; :class:`ParseError` with the line for anything malformed."""
    text = read_text(path, kind="BVH")
    lines = text.splitlines()
    joints: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[tuple[str, ...]] = []
    stack: list[int] = []
    pending: int | None = None
    i = 0

    def fail(msg: str, line: int) -> ParseError:
        return ParseError(msg, path=path, line=line)

    while i < len(lines):
        tok = lines[i].split()
        i += 1
        if not tok or tok[0] == "HIERARCHY":
            continue
        key = tok[0]
        if key in ("ROOT", "JOINT") or (key == "End" and len(tok) > 1 and tok[1] == "Site"):
            name = tok[1] if key != "End" else f"{joints[stack[-1]]}/end"
            joints.append(name)
            parents.append(stack[-1] if stack else -1)
            offsets.append([0.0, 0.0, 0.0])
            channels.append(())
            pending = len(joints) - 1
        elif key == "{":
            if pending is None:
                raise fail("'{' without a joint", i)
            stack.append(pending)
            pending = None
        elif key == "}":
            if not stack:
                raise fail("unbalanced '}'", i)
            stack.pop()
        elif key == "OFFSET":
            try:
                offsets[stack[-1]] = [float(x) for x in tok[1:4]]
            except (ValueError, IndexError):
                raise fail("OFFSET: expected three numbers", i) from None
        elif key == "CHANNELS":
            try:
                n = int(tok[1])
            except (ValueError, IndexError):
                raise fail("CHANNELS: expected a count", i) from None
            channels[stack[-1]] = tuple(tok[2 : 2 + n])
        elif key == "MOTION":
            break
        else:
            raise fail(f"unexpected {key!r} in the hierarchy", i)
    try:
        n_frames = int(lines[i].split(":")[1])
        frame_time = float(lines[i + 1].split(":")[1])
    except (IndexError, ValueError):
        raise fail("expected 'Frames: N' and 'Frame Time: T' after MOTION", i + 1) from None
    rows = [ln.split() for ln in lines[i + 2 : i + 2 + n_frames]]
    width = sum(len(c) for c in channels)
    try:
        motion = np.array([[float(x) for x in r] for r in rows], dtype=np.float64).reshape(n_frames, width)
    except ValueError:
        raise fail(f"expected {n_frames} frames of {width} numbers", i + 3) from None
    return BVH(
        joints=tuple(joints), parents=tuple(parents), offsets=np.array(offsets), channels=tuple(channels),
        frame_time=frame_time, motion=motion,
    )  # fmt: skip
