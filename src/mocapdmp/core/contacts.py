"""The floor, the feet and their contacts: what makes motion look physically plausible.

A :class:`Ground` holds what a model learns about the floor from its
training motions: the up axis (:attr:`Skeleton.up_axis`), the floor height
(the lowest foot point of all training frames) and, for each foot point
(:func:`mocapdmp.core.naming.feet`: on CMU the ends of ``lfoot``, ``ltoes``,
``rfoot``, ``rtoes``, the ball of the foot and the toe tip), its *rest
height*: how high that point sits above the floor when it stands on it (the
5th percentile of its height over the training frames; markers and bone
ends sit above the sole, by 5 to 27 mm on CMU subject 35).

Contacts (:func:`contacts`). A foot point is in contact in a frame when it
is less than :data:`CONTACT_HEIGHT` (10 mm) above its rest height. The
rule uses the height only, so that it can be applied to generated motion,
where the speed is what is being judged: foot skating is the horizontal
speed of the points in contact. Training data is labelled with a speed
limit as well (:data:`CONTACT_SPEED`, 0.5 m/s: a planted foot moves slower
than that, a swinging foot passing low over the floor much faster). On CMU
subject 35 (6 walks, 6 runs at 30 fps) the height rule marks 33% of the
walks' and 16% of the runs' foot-point frames as contacts, at 0.08 to
0.14 m/s (walks) and 0.13 to 0.22 m/s (runs): the source's own skating,
mostly the roll of the foot and 30 fps differences.

Lengths are converted to metres with :attr:`Skeleton.metres_per_unit`;
speeds are central differences over the motion's frames.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import DataError, MocapDmpError
from .motion import Motion
from .skeleton import Skeleton, body_root

CONTACT_HEIGHT = 0.010
"""Metres above a point's rest height below which it is in contact."""
CONTACT_SPEED = 0.5
"""m/s: training-data contacts also move slower than this (:func:`contacts` with ``speed_limit``)."""
PENETRATION_TOLERANCE = 0.005
"""Metres below the floor a frame may reach before it counts as penetrating."""
REST_PERCENTILE = 5.0
"""Percentile of a point's training heights taken as its rest height."""
CONTACT_DURATION = 0.1
"""Seconds a point must stay low to be in contact: a swinging toe passes low over the floor for less."""


class NoFeetError(DataError):
    """The skeleton has no foot joints mocapdmp recognises: contacts cannot be computed."""


@dataclass(frozen=True)
class Ground:
    """The floor and the feet of a skeleton, learned from motions.

    Attributes
    ----------
    up : int
        Index (0, 1, 2 for X, Y, Z) of the up axis.
    floor : float
        Floor height along the up axis, in the skeleton's length unit.
    points : tuple of str
        The foot points, as named in :class:`~mocapdmp.core.kinematics.Pose`.
    sides : tuple of str
        ``left`` or ``right`` for each point.
    rest : ndarray, shape (n_points,)
        Each point's rest height above the floor, metres.
    metres_per_unit : float
    """

    up: int
    floor: float
    points: tuple[str, ...]
    sides: tuple[str, ...]
    rest: np.ndarray
    metres_per_unit: float

    @property
    def horizontal(self) -> list[int]:
        return [a for a in range(3) if a != self.up]

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The arrays a checkpoint stores (names and sides follow from the skeleton)."""
        return {"floor": np.array([self.floor, float(self.up)]), "rest": np.asarray(self.rest, dtype=np.float64)}

    @classmethod
    def from_arrays(cls, skeleton: Skeleton, arrays: dict[str, np.ndarray]) -> Ground:
        points, sides = foot_points(skeleton)
        floor = np.asarray(arrays["floor"], dtype=np.float64).ravel()
        rest = np.asarray(arrays["rest"], dtype=np.float64).ravel()
        if floor.shape != (2,) or rest.shape != (len(points),) or int(floor[1]) not in (0, 1, 2):
            raise DataError(
                f"the checkpoint's ground arrays do not fit skeleton {skeleton.name!r} "
                f"({len(points)} foot points, floor shape {floor.shape}, rest shape {rest.shape})"
            )
        return cls(up=int(floor[1]), floor=float(floor[0]), points=points, sides=sides, rest=rest,
                   metres_per_unit=skeleton.metres_per_unit)  # fmt: skip


def foot_points(skeleton: Skeleton) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The foot points of ``skeleton`` and the side of each.

    Raises
    ------
    NoFeetError
        If the skeleton's names follow no scheme or it lacks a foot on a side.
    """
    from .naming import feet

    try:
        found = feet(skeleton)
    except MocapDmpError:
        raise NoFeetError(
            f"skeleton {skeleton.name!r} follows no naming scheme mocapdmp knows, so its feet are unknown "
            "(see `mocapdmp info` for the schemes)"
        ) from None
    lacking = [side for side in ("left", "right") if not found.get(side)]
    if lacking:
        raise NoFeetError(f"skeleton {skeleton.name!r} has no {' and no '.join(lacking)} foot joint mocapdmp recognises")
    points = tuple(p for side in ("left", "right") for p in found[side])
    sides = tuple(side for side in ("left", "right") for _ in found[side])
    return points, sides


def up_index(skeleton: Skeleton) -> int:
    return "XYZ".index(skeleton.up_axis)


def point_positions(motion: Motion, points: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """Positions (T, P, 3) of the named Pose points and (T, 3) of the travel joint, skeleton units."""
    from .kinematics import forward_kinematics

    pose = forward_kinematics(motion)
    index = {n: i for i, n in enumerate(pose.names)}
    root = body_root(motion.skeleton)
    return pose.positions[:, [index[p] for p in points]], pose.positions[:, index.get(root, 0)]


def learn_ground(motions: Sequence[Motion]) -> Ground:
    """The floor and rest heights from training motions (see the module docstring).

    Raises
    ------
    NoFeetError
        If the skeleton's feet are not recognised.
    """
    if not motions:
        raise DataError("no motions to find the floor in")
    sk = motions[0].skeleton
    points, sides = foot_points(sk)
    up = up_index(sk)
    heights = np.concatenate([point_positions(m, points)[0][..., up] for m in motions])
    heights = heights[np.isfinite(heights).all(axis=1)]
    if heights.size == 0:
        raise DataError("no complete frame to find the floor in")
    floor = float(heights.min())
    mpu = sk.metres_per_unit
    rest = (np.percentile(heights, REST_PERCENTILE, axis=0) - floor) * mpu
    return Ground(up=up, floor=floor, points=points, sides=sides, rest=rest, metres_per_unit=mpu)


def speeds(positions: np.ndarray, fps: float) -> np.ndarray:
    """Speed of points (T, ..., D) over time by central differences, shape (T, ...)."""
    if positions.shape[0] < 2:
        return np.zeros(positions.shape[:-1])
    return np.linalg.norm(np.gradient(positions, 1.0 / fps, axis=0), axis=-1)


def heights_above_floor(positions: np.ndarray, ground: Ground) -> np.ndarray:
    """Height in metres of points (..., 3) above the floor."""
    return (positions[..., ground.up] - ground.floor) * ground.metres_per_unit


def contacts(
    heights: np.ndarray,
    rest: np.ndarray,
    *,
    fps: float | None = None,
    speed: np.ndarray | None = None,
    speed_limit: float | None = None,
) -> np.ndarray:
    """Which foot points touch the floor, shape (T, P), from heights (T, P) in metres above the floor.

    A point is in contact when it is less than :data:`CONTACT_HEIGHT` above
    its rest height (``rest``, (P,)); with ``fps``, only in runs of frames
    lasting :data:`CONTACT_DURATION` or longer; with ``speed_limit``, only
    while it moves slower than that (``speed`` (T, P) in m/s).
    """
    c = heights < np.asarray(rest)[None, :] + CONTACT_HEIGHT
    if speed_limit is not None:
        if speed is None:
            raise ValueError("speed_limit needs speed")
        c &= speed < speed_limit
    if fps is not None:
        c = _lasting(c, max(1, int(np.ceil(CONTACT_DURATION * fps - 1e-9))))
    return c


def _lasting(c: np.ndarray, n: int) -> np.ndarray:
    """``c`` (T, P) without the runs of True shorter than ``n`` frames."""
    out = np.zeros_like(c)
    for p in range(c.shape[1]):
        edges = np.diff(np.concatenate([[0], c[:, p].astype(np.int8), [0]]))
        for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)):
            if b - a >= n:
                out[a:b, p] = True
    return out


def interior(c: np.ndarray) -> np.ndarray:
    """Contact frames (T, P) whose neighbours are contacts too: where a central difference sees only contact."""
    inner = c.copy()
    inner[1:] &= c[:-1]
    inner[:-1] &= c[1:]
    inner[0] = inner[-1] = False
    return inner


@dataclass(frozen=True)
class Physics:
    """How physically plausible a motion is, measured against a :class:`Ground`.

    Attributes
    ----------
    frames : int
    lowest_mm : float
        The lowest foot point over all frames, mm above the floor (negative: below it).
    frames_below : int
        Frames whose lowest foot point is more than 5 mm below the floor.
    float_mm : float
        Median over frames of the lowest foot point's height above its rest
        height, mm: how far above the floor the body is carried.
    skating : float
        Mean horizontal speed of the foot points in contact (m/s), over the
        frames whose neighbours are contacts too (a central difference at a
        contact's first or last frame sees the foot land or lift off); NaN
        without contacts.
    contact_fraction : float
        Fraction of foot-point frames in contact.
    root_speed : float
        Mean horizontal speed of the travel joint (m/s): horizontal path length over duration.
    """

    frames: int
    lowest_mm: float
    frames_below: int
    float_mm: float
    skating: float
    contact_fraction: float
    root_speed: float

    @property
    def penetration_mm(self) -> float:
        """How deep the lowest foot point reaches below the floor (0 if never)."""
        return max(0.0, -self.lowest_mm)

    def to_json(self) -> dict[str, Any]:
        return {
            "frames": self.frames,
            "lowest_foot_mm": round(self.lowest_mm, 2),
            "penetration_mm": round(self.penetration_mm, 2),
            "frames_below_5mm": self.frames_below,
            "float_mm": round(self.float_mm, 2),
            "foot_skating_m_s": None if not np.isfinite(self.skating) else round(self.skating, 4),
            "contact_fraction": round(self.contact_fraction, 4),
            "root_speed_m_s": round(self.root_speed, 4),
        }


def measure(motion: Motion, ground: Ground) -> Physics:
    """Penetration, float, foot skating and root speed of ``motion`` (see :class:`Physics`)."""
    if motion.n_frames == 0:
        raise DataError(f"motion {motion.name!r} has no frames to measure")
    pts, root = point_positions(motion, ground.points)
    h = heights_above_floor(pts, ground)
    lowest = h.min(axis=1)
    horizontal = pts[..., ground.horizontal] * ground.metres_per_unit
    v = speeds(horizontal, motion.fps)
    c = contacts(h, ground.rest, fps=motion.fps)
    inner = interior(c)
    path = root[:, ground.horizontal] * ground.metres_per_unit
    duration = (motion.n_frames - 1) / motion.fps
    length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    return Physics(
        frames=motion.n_frames,
        lowest_mm=float(lowest.min() * 1000),
        frames_below=int((lowest < -PENETRATION_TOLERANCE).sum()),
        float_mm=float(np.median((h - ground.rest[None, :]).min(axis=1)) * 1000),
        skating=float(v[inner].mean()) if inner.any() else float("nan"),
        contact_fraction=float(c.mean()),
        root_speed=length / duration if duration > 0 else 0.0,
    )
