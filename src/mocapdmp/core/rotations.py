"""Rotations: Euler angles in any order, quaternions, and a continuous coding for models.

Conventions (the BVH ones):

- An Euler ``order`` names the axes in the order the angles are listed,
  as *intrinsic* rotations: ``order="ZXY"`` with angles ``(a, b, c)`` is
  ``R = Rz(a) @ Rx(b) @ Ry(c)``. One, two or three distinct axes
  (Tait-Bryan); angles in degrees.
- Quaternions are ``(w, x, y, z)``, arrays of shape ``(..., 4)``.
- A rotation vector is ``angle * axis`` in radians, shape ``(..., 3)``.

Euler angles from mocap files wrap at +-180 degrees and flip branch near
gimbal lock (``b = +-90`` for the middle angle), so the same smooth
movement can jump by 360 or 180 degrees from one frame to the next.
:func:`matrix_to_euler` therefore takes, frame by frame, the Euler triple
closest to the previous frame's (among both Tait-Bryan branches and every
multiple of 360 degrees), and :func:`euler_to_rotvec` /
:func:`rotvec_to_euler` code a joint's rotation as the logarithm of its
quaternion relative to a reference rotation, with the quaternion's sign
kept continuous over time: a smooth rotation gives a smooth rotation vector
and back, whatever its Euler angles do.

:func:`encode_rotations` and :func:`decode_rotations` apply that coding to
the channels of a motion (every joint with three rotation channels), for
the model layer; :func:`constant_channels` names the position channels that
never change (bone lengths), to be filled in rather than modelled.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .errors import ConfigError, DataError
from .motion import unwrap_angles
from .skeleton import ROTATION_DOFS, Skeleton, is_rotation

_AXES = "XYZ"
LOCK_COS = 1e-7
"""Below this ``|cos b|`` a Tait-Bryan triple is taken as gimbal-locked (only ``a +- c`` is defined)."""


def check_order(order: str) -> str:
    """``order`` in upper case; :class:`ConfigError` unless 1 to 3 distinct axes of X, Y, Z."""
    up = str(order).upper()
    if not 1 <= len(up) <= 3 or any(a not in _AXES for a in up) or len(set(up)) != len(up):
        raise ConfigError(f"Euler order must be 1 to 3 distinct axes of X, Y, Z (e.g. ZXY), got {order!r}")
    return up


def _elementary(axis: str, angle_rad: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    out = np.zeros(angle_rad.shape + (3, 3))
    i = _AXES.index(axis)
    j, k = (i + 1) % 3, (i + 2) % 3
    out[..., i, i] = 1.0
    out[..., j, j] = c
    out[..., k, k] = c
    out[..., j, k] = -s
    out[..., k, j] = s
    return out


def euler_to_matrix(angles_deg: np.ndarray, order: str) -> np.ndarray:
    """Rotation matrices from intrinsic Euler angles.

    Parameters
    ----------
    angles_deg : array, shape (..., len(order))
        ``angles_deg[..., n]`` is the angle about axis ``order[n]``, degrees.
    order : str
        ``ZXY`` means ``Rz @ Rx @ Ry``.

    Returns
    -------
    array, shape (..., 3, 3)
    """
    order = check_order(order)
    a = np.radians(np.asarray(angles_deg, dtype=np.float64))
    if a.shape[-1:] != (len(order),):
        raise DataError(f"Euler angles for order {order} need a last axis of {len(order)}, got shape {a.shape}")
    R = _elementary(order[0], a[..., 0])
    for n in range(1, len(order)):
        R = R @ _elementary(order[n], a[..., n])
    return R


def _principal(R: np.ndarray, order: str) -> tuple[np.ndarray, np.ndarray]:
    """Principal Euler angles (radians, middle angle in [-90, 90] for three axes) and the lock mask."""
    i = _AXES.index(order[0])
    if len(order) == 1:
        j, k = (i + 1) % 3, (i + 2) % 3
        return np.arctan2(R[..., k, j], R[..., j, j])[..., None], np.zeros(R.shape[:-2], dtype=bool)
    j = _AXES.index(order[1])
    k = 3 - i - j
    s = 1.0 if (j - i) % 3 == 1 else -1.0  # +1 for the cyclic orders XYZ, YZX, ZXY
    a_lock = np.arctan2(s * R[..., k, j], R[..., j, j])  # exact whenever the third angle is 0
    if len(order) == 2:
        b = np.arctan2(s * R[..., i, k], R[..., i, i])
        return np.stack([a_lock, b], axis=-1), np.zeros(R.shape[:-2], dtype=bool)
    sb = np.clip(s * R[..., i, k], -1.0, 1.0)
    b = np.arcsin(sb)
    a = np.arctan2(-s * R[..., j, k], R[..., k, k])
    c = np.arctan2(-s * R[..., i, j], R[..., i, i])
    lock = np.sqrt(np.maximum(0.0, 1.0 - sb * sb)) < LOCK_COS
    a = np.where(lock, a_lock, a)
    c = np.where(lock, 0.0, c)
    return np.stack([a, b, c], axis=-1), lock


def principal_euler(R: np.ndarray, order: str) -> np.ndarray:
    """Intrinsic Euler angles (..., len(order)) in degrees of rotations (..., 3, 3), on the principal branch.

    Every angle in [-180, 180], the middle one of three in [-90, 90]; at
    gimbal lock the third angle is 0 (see :func:`matrix_to_euler` for
    angles continuous over time).
    """
    return np.degrees(_principal(np.asarray(R, dtype=np.float64), check_order(order))[0])


def _near(x: float, ref: float) -> float:
    """``x`` plus the multiple of 360 that brings it closest to ``ref``."""
    return x + 360.0 * round((ref - x) / 360.0)


def matrix_to_euler(R: np.ndarray, order: str, *, start: np.ndarray | None = None) -> np.ndarray:
    """Euler angles of a sequence of rotations, continuous over time.

    Frame ``t`` gets, among every Euler triple of its rotation (both
    Tait-Bryan branches, any multiple of 360 degrees per angle, and at
    gimbal lock the whole family ``a + c`` or ``a - c`` fixed), the one
    closest to frame ``t - 1``'s. Frame 0 is taken closest to ``start``,
    or on the principal branch (angles in [-180, 180], middle in [-90, 90]).

    Parameters
    ----------
    R : array, shape (n_frames, 3, 3)
    order : str
        Intrinsic order of the result (see the module docstring).
    start : array, shape (len(order),), optional
        Degrees; e.g. a file's first frame, to reproduce its branch.

    Returns
    -------
    array, shape (n_frames, len(order))
        Degrees, free of 360-degree wraps and branch flips.
    """
    order = check_order(order)
    R = np.asarray(R, dtype=np.float64)
    if R.ndim != 3 or R.shape[1:] != (3, 3):
        raise DataError(f"expected rotation matrices of shape (n_frames, 3, 3), got {R.shape}")
    n = len(order)
    principal, lock = _principal(R, order)
    principal = np.degrees(principal)
    if start is not None:
        start = np.asarray(start, dtype=np.float64).reshape(n)
    out = np.empty_like(principal)
    if R.shape[0] == 0:
        return out
    if n < 3:
        # one or two axes: the angles are unique up to full turns
        out[:] = principal
        if start is not None and np.isfinite(principal[0]).all():
            out[0] = [_near(x, r) for x, r in zip(principal[0], start)]
        return unwrap_angles(out, period=360.0)
    sigma = _lock_sign(order)
    prev = None if start is None else [float(v) for v in start]
    rows = principal.tolist()
    locked = lock.tolist()
    for t, (a, b, c) in enumerate(rows):
        if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
            out[t] = math.nan  # a missing frame; the next one continues from the last known
            continue
        if prev is None:
            best = [a, b, c]
        elif locked[t]:
            # only a + sigma(b) * c is defined: share the change between a and c
            sg = sigma * (1.0 if b > 0 else -1.0)
            a0 = _near(a, prev[0] + sg * prev[2])
            shift = (prev[0] - a0 - sg * prev[2]) / 2.0
            best = [a0 + shift, _near(b, prev[1]), -sg * shift]
        else:
            best, dist = [a, b, c], math.inf
            for cand in ((a, b, c), (a + 180.0, 180.0 - b, c + 180.0)):
                moved = [_near(x, p) for x, p in zip(cand, prev)]
                d = sum((x - p) ** 2 for x, p in zip(moved, prev))
                if d < dist:
                    best, dist = moved, d
        out[t] = best
        prev = best
    return out


def _lock_sign(order: str) -> float:
    """``sigma`` such that at ``b = +90`` degrees only ``a + sigma * c`` matters (``-sigma`` at ``b = -90``)."""
    base = euler_to_matrix(np.array([10.0, 90.0, 0.0]), order)
    plus = euler_to_matrix(np.array([0.0, 90.0, 10.0]), order)
    return 1.0 if np.allclose(base, plus, atol=1e-9) else -1.0


def euler_to_quat(angles_deg: np.ndarray, order: str) -> np.ndarray:
    """Quaternions ``(w, x, y, z)`` of intrinsic Euler angles, shape (..., 4)."""
    order = check_order(order)
    a = np.radians(np.asarray(angles_deg, dtype=np.float64))
    if a.shape[-1:] != (len(order),):
        raise DataError(f"Euler angles for order {order} need a last axis of {len(order)}, got shape {a.shape}")
    q = None
    for n, axis in enumerate(order):
        e = np.zeros(a.shape[:-1] + (4,))
        e[..., 0] = np.cos(a[..., n] / 2)
        e[..., 1 + _AXES.index(axis)] = np.sin(a[..., n] / 2)
        q = e if q is None else quat_mul(q, e)
    assert q is not None
    return q


def quat_mul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The Hamilton product ``p q`` (rotate by ``q``, then by ``p``), shape (..., 4)."""
    pw, px, py, pz = np.moveaxis(np.asarray(p, dtype=np.float64), -1, 0)
    qw, qx, qy, qz = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    return np.stack(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ],
        axis=-1,
    )


def quat_conj(q: np.ndarray) -> np.ndarray:
    """The conjugate (the inverse of a unit quaternion)."""
    out = np.array(q, dtype=np.float64, copy=True)
    out[..., 1:] *= -1.0
    return out


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of quaternions (normalised first)."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=-2,
    )


def continuous_quat(q: np.ndarray, *, reference: np.ndarray | None = None) -> np.ndarray:
    """Flip signs along time so that consecutive quaternions lie in the same hemisphere.

    Parameters
    ----------
    q : array, shape (n_frames, 4)
    reference : array, shape (4,), optional
        Frame 0 is put in the hemisphere of this quaternion (default the
        identity), so that motions coded separately agree.
    """
    q = np.array(q, dtype=np.float64, copy=True)
    ok = np.flatnonzero(np.isfinite(q).all(axis=1))  # a missing frame is bridged over
    if not ok.size:
        return q
    ref = np.array([1.0, 0.0, 0.0, 0.0]) if reference is None else np.asarray(reference, dtype=np.float64)
    v = q[ok]
    dots = np.einsum("ti,ti->t", v[1:], v[:-1])
    flips = np.concatenate([[np.dot(v[0], ref) < 0], dots < 0])
    q[ok] = v * np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)[:, None]
    return q


def quat_log(q: np.ndarray) -> np.ndarray:
    """Rotation vectors ``angle * axis`` (radians) of unit quaternions, shape (..., 3).

    ``w`` is not forced positive: the angle runs from 0 to 2 pi, so a
    sign-continuous quaternion path gives a continuous rotation vector.
    """
    q = np.asarray(q, dtype=np.float64)
    v = q[..., 1:]
    norm = np.linalg.norm(v, axis=-1)
    angle = 2.0 * np.arctan2(norm, q[..., 0])
    # angle / norm -> 2 / w as norm -> 0 (w = +-1 there)
    scale = np.where(norm > 1e-12, angle / np.maximum(norm, 1e-300), 2.0 / np.where(q[..., 0] < 0, -1.0, 1.0))
    return v * scale[..., None]


def quat_exp(v: np.ndarray) -> np.ndarray:
    """Unit quaternions of rotation vectors (radians), shape (..., 4); the inverse of :func:`quat_log`."""
    v = np.asarray(v, dtype=np.float64)
    angle = np.linalg.norm(v, axis=-1)
    half = angle / 2.0
    # sin(half) / angle -> 1/2 as angle -> 0
    k = np.where(angle > 1e-12, np.sin(half) / np.maximum(angle, 1e-300), 0.5 - angle * angle / 48.0)
    return np.concatenate([np.cos(half)[..., None], v * k[..., None]], axis=-1)


def mean_quat(q: np.ndarray) -> np.ndarray:
    """The rotation that is the chordal mean of quaternions (Markley's eigenvector), ``w >= 0``.

    Parameters
    ----------
    q : array, shape (n, 4)
        Either sign of each is fine.
    """
    q = np.asarray(q, dtype=np.float64).reshape(-1, 4)
    q = q[np.isfinite(q).all(axis=1)]
    if not len(q):
        return np.array([1.0, 0.0, 0.0, 0.0])
    _, vecs = np.linalg.eigh(q.T @ q)
    m = vecs[:, -1]
    return m if m[0] >= 0 else -m


def euler_to_rotvec(angles_deg: np.ndarray, order: str, *, reference: np.ndarray | None = None) -> np.ndarray:
    """The continuous coding of a joint's rotations: ``log(reference^-1 q_t)`` with continuous sign.

    Parameters
    ----------
    angles_deg : array, shape (n_frames, 3)
        Intrinsic Euler angles in ``order``.
    reference : array, shape (4,), optional
        The rotation the coding is centred on (default the identity); a
        joint's mean rotation keeps the values small and away from the
        2 pi singularity of the logarithm.

    Returns
    -------
    array, shape (n_frames, 3)
        Radians.
    """
    q = euler_to_quat(angles_deg, order)
    if reference is not None:
        q = quat_mul(quat_conj(np.asarray(reference, dtype=np.float64)), q)
    return quat_log(continuous_quat(q))


def rotvec_to_euler(
    rotvec: np.ndarray,
    order: str,
    *,
    reference: np.ndarray | None = None,
    start: np.ndarray | None = None,
) -> np.ndarray:
    """The inverse of :func:`euler_to_rotvec`: continuous Euler angles (degrees) in ``order``.

    ``start`` (degrees) picks the Euler branch of frame 0, e.g. the source's
    first frame; see :func:`matrix_to_euler`.
    """
    q = quat_exp(rotvec)
    if reference is not None:
        q = quat_mul(np.asarray(reference, dtype=np.float64), q)
    return matrix_to_euler(quat_to_matrix(q), order, start=start)


def angle_jumps(angles: np.ndarray, *, threshold: float = 180.0) -> np.ndarray:
    """How many frame-to-frame steps of each channel exceed ``threshold`` (degrees).

    Parameters
    ----------
    angles : array, shape (n_frames, n_channels)

    Returns
    -------
    array of int, shape (n_channels,)
    """
    a = np.asarray(angles, dtype=np.float64)
    if a.ndim != 2:
        raise DataError(f"expected angles of shape (n_frames, n_channels), got {a.shape}")
    steps = np.abs(np.diff(a, axis=0))
    return (np.nan_to_num(steps, nan=0.0) > threshold).sum(axis=0)


# -- the coding of a motion's channels ---------------------------------------


@dataclass(frozen=True)
class RotationCoding:
    """How :func:`encode_rotations` turns Euler channels into continuous ones.

    Attributes
    ----------
    channels : tuple of str
        The Euler channels it reads and :func:`decode_rotations` gives back.
    coded : tuple of str
        The coded channels: every coded joint's Euler channels become
        ``joint.vx``, ``joint.vy``, ``joint.vz`` (its rotation vector, in
        radians, relative to its reference) at the place of its first
        rotation channel; every other channel is copied unchanged, the
        angles among them unwrapped.
    joints : tuple of str
        The coded joints.
    orders : tuple of str
        Each coded joint's intrinsic Euler order.
    euler : tuple of tuple of str
        Each coded joint's three Euler channels, in ``order``.
    reference : ndarray, shape (n_joints, 4)
        Each coded joint's reference quaternion.
    period : float
        A full turn in the channels' angle unit (360 or 2 pi).
    """

    channels: tuple[str, ...]
    coded: tuple[str, ...]
    joints: tuple[str, ...]
    orders: tuple[str, ...]
    euler: tuple[tuple[str, str, str], ...]
    reference: np.ndarray = field(repr=False)
    period: float = 360.0


def euler_joints(skeleton: Skeleton, channels: Sequence[str]) -> dict[str, tuple[str, tuple[str, str, str]]]:
    """Joints with three rotation channels among ``channels``: name -> (intrinsic order, its channels in that order).

    BVH joints use their file order. An ASF bone (or the root) turns by
    ``M`` from its dof in its axis order, extrinsic (``XYZ`` is ``Rz Ry
    Rx``), which is the intrinsic order reversed.
    """
    have = set(channels)
    out: dict[str, tuple[str, tuple[str, str, str]]] = {}
    for name in skeleton.joint_names:
        dof = skeleton.dof_of(name)
        rot = [d for d in dof if d in ROTATION_DOFS]
        if len(rot) != 3:
            continue
        if skeleton.is_bvh:
            order = skeleton.joint(name).rotation_order
        elif name == "root":  # the root's rotation dof in their listed order, extrinsic
            order = "".join(d[1].upper() for d in rot)[::-1]
        else:
            order = skeleton.bone(name).axis_order.upper()[::-1]
        by_axis = {d[1].upper(): f"{name}.{d}" for d in rot}
        names = tuple(by_axis[a] for a in order)
        if all(c in have for c in names):
            out[name] = (order, names)  # type: ignore[assignment]
    return out


def rotation_coding(
    skeleton: Skeleton,
    channels: Sequence[str],
    motions: Sequence[np.ndarray] = (),
    *,
    joints: Sequence[str] | None = None,
) -> RotationCoding:
    """The coding of ``channels``, with each joint's reference the mean rotation over ``motions``.

    Parameters
    ----------
    skeleton : Skeleton
    channels : sequence of str
        The Euler channels to code (e.g. a model's channels), in skeleton order.
    motions : sequence of arrays, shape (n_frames, len(channels))
        Values to take the references from (none: the identity).
    joints : sequence of str, optional
        The joints to code (default every joint with its three rotation
        channels in ``channels``); others are copied (and unwrapped).
        Leave out a joint that spins freely, e.g. a body root turning round
        and round: a rotation vector cannot follow more than one full turn.
    """
    channels = tuple(channels)
    available = euler_joints(skeleton, channels)
    chosen = list(available) if joints is None else list(joints)
    for j in chosen:
        if j not in available:
            raise DataError(f"joint {j!r} has no three rotation channels among the channels to code")
    index = {c: i for i, c in enumerate(channels)}
    unit = 180.0 / math.pi if skeleton.units.angle == "rad" else 1.0
    refs = []
    for j in chosen:
        order, names = available[j]
        cols = [index[c] for c in names]
        qs = [euler_to_quat(np.asarray(v)[:, cols] * unit, order) for v in motions]
        refs.append(mean_quat(np.concatenate(qs)) if qs else np.array([1.0, 0.0, 0.0, 0.0]))
    first = {available[j][1][0]: j for j in chosen}
    skip = {c for j in chosen for c in available[j][1]}
    coded: list[str] = []
    for c in channels:
        if c in first:
            coded += [f"{first[c]}.vx", f"{first[c]}.vy", f"{first[c]}.vz"]
        elif c not in skip:
            coded.append(c)
    return RotationCoding(
        channels=channels,
        coded=tuple(coded),
        joints=tuple(chosen),
        orders=tuple(available[j][0] for j in chosen),
        euler=tuple(available[j][1] for j in chosen),
        reference=np.array(refs).reshape(len(chosen), 4),
        period=360.0 if skeleton.units.angle == "deg" else 2.0 * math.pi,
    )


def encode_rotations(values: np.ndarray, coding: RotationCoding) -> np.ndarray:
    """Euler channel values (n_frames, len(coding.channels)) -> coded values (n_frames, len(coding.coded))."""
    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != len(coding.channels):
        raise DataError(f"expected values of shape (n_frames, {len(coding.channels)}), got {v.shape}")
    unit = 360.0 / coding.period
    index = {c: i for i, c in enumerate(coding.channels)}
    out = np.empty((v.shape[0], len(coding.coded)))
    cindex = {c: i for i, c in enumerate(coding.coded)}
    for j, order, names, ref in zip(coding.joints, coding.orders, coding.euler, coding.reference):
        cols = [index[c] for c in names]
        out[:, cindex[f"{j}.vx"] : cindex[f"{j}.vx"] + 3] = euler_to_rotvec(v[:, cols] * unit, order, reference=ref)
    for c, i in cindex.items():
        if c in index:
            col = v[:, index[c]]
            out[:, i] = unwrap_angles(col[:, None], period=coding.period)[:, 0] if is_rotation(c) else col
    return out


def decode_rotations(
    coded: np.ndarray,
    coding: RotationCoding,
    *,
    start: np.ndarray | None = None,
) -> np.ndarray:
    """Coded values back to Euler channel values (n_frames, len(coding.channels)), continuous.

    ``start`` (values of ``coding.channels`` for one frame, e.g. the source's
    first frame) picks each joint's Euler branch at frame 0.
    """
    x = np.asarray(coded, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != len(coding.coded):
        raise DataError(f"expected coded values of shape (n_frames, {len(coding.coded)}), got {x.shape}")
    unit = 360.0 / coding.period
    index = {c: i for i, c in enumerate(coding.channels)}
    cindex = {c: i for i, c in enumerate(coding.coded)}
    out = np.empty((x.shape[0], len(coding.channels)))
    for c, i in cindex.items():
        if c in index:
            out[:, index[c]] = x[:, i]
    s = None if start is None else np.asarray(start, dtype=np.float64).reshape(len(coding.channels))
    for j, order, names, ref in zip(coding.joints, coding.orders, coding.euler, coding.reference):
        cols = [index[c] for c in names]
        k = cindex[f"{j}.vx"]
        first = None if s is None else s[cols] * unit
        out[:, cols] = rotvec_to_euler(x[:, k : k + 3], order, reference=ref, start=first) / unit
    return out


def constant_channels(
    motions: Sequence[np.ndarray] | np.ndarray,
    channels: Sequence[str],
    *,
    tol: float = 1e-4,
    positions_only: bool = True,
) -> dict[str, float]:
    """The channels that never change over ``motions``, with their values: fill values, not model channels.

    On BVH files these are the position channels of joints whose local
    position is their bone length (every Bandai joint below ``Hips``).

    Parameters
    ----------
    motions : array, shape (n_frames, n_channels), or a sequence of such arrays
        All on ``channels``; NaN values are ignored.
    channels : sequence of str
    tol : float
        Largest range (max - min over every frame of every motion) that
        still counts as constant, in the channel's unit (default 1e-4: a
        micrometre in a centimetre file).
    positions_only : bool
        Consider only position (non-angle) channels (default).

    Returns
    -------
    dict
        Channel name -> its median value, in ``channels`` order.
    """
    blocks = [motions] if isinstance(motions, np.ndarray) else list(motions)
    if not blocks:
        raise DataError("no motions given")
    pooled = np.concatenate([np.asarray(b, dtype=np.float64).reshape(-1, len(channels)) for b in blocks])
    out: dict[str, float] = {}
    for i, c in enumerate(channels):
        if positions_only and is_rotation(c):
            continue
        col = pooled[:, i]
        col = col[np.isfinite(col)]
        if col.size and float(col.max() - col.min()) <= tol:
            out[c] = float(np.median(col))
    return out

