"""Feet on the ground: a post-process that keeps a motion above the floor and its planted feet still.

:func:`correct` takes a motion and the :class:`~mocapdmp.core.contacts.Ground`
its model learned, and changes it in two steps, both pure numpy:

1. **Root height.** In every frame whose lowest foot point is below the
   floor, the body is raised by that depth (the travel joint's up channel).
   The lift is a smoothed running maximum (window :data:`LIFT_WINDOW`
   seconds), never smaller than the depth it must cover, so the body rises
   and settles without a jolt.
2. **Foot locking.** Each foot point in contact (:func:`~mocapdmp.core.contacts.contacts`,
   the height rule) should not move horizontally. For each foot, the
   horizontal offset ``D(t)`` that cancels the mean motion of its points in
   contact is accumulated over a contact, ``D(t) = D(t-1) - mean_p (x_p(t) -
   x_p(t-1))``, and decays linearly to zero within :data:`BLEND_OUT` seconds
   after it; ``D`` is continuous, so the lock blends in and out. The ankle
   is moved by ``D`` with two-bone IK on the thigh and shank
   (:func:`mocapdmp.core.ik.two_bone_ik`), the knee bending about its hinge;
   the foot keeps its global orientation (as far as its dof allow), so its
   points move with the ankle.

With the root in place (no learned travel) a walk treads on the spot: its
feet slide by design, and only the first step applies.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.contacts import Ground, contacts, heights_above_floor
from ..core.errors import DataError
from ..core.ik import two_bone_ik
from ..core.kinematics import Pose, euler_matrix, forward_kinematics
from ..core.motion import Motion
from ..core.naming import resolve_groups
from ..core.rotations import principal_euler
from ..core.skeleton import Skeleton, travel_channels

LIFT_WINDOW = 0.2
"""Seconds over which the root's lift is smoothed."""
BLEND_OUT = 0.2
"""Seconds in which a foot's lock offset returns to zero after its contact ends."""


@dataclass(frozen=True)
class Correction:
    """A corrected motion and what the correction did.

    Attributes
    ----------
    motion : Motion
    lifted_frames : int
        Frames whose body was raised.
    max_lift_mm : float
    locked_frames : int
        Foot-frames moved by the foot lock (both feet counted).
    max_offset_mm : float
        The largest horizontal foot offset the lock applied.
    unreached_frames : int
        Foot-frames where the leg could not reach the locked position (knee straight).
    notes : tuple of str
    """

    motion: Motion
    lifted_frames: int = 0
    max_lift_mm: float = 0.0
    locked_frames: int = 0
    max_offset_mm: float = 0.0
    unreached_frames: int = 0
    notes: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        return {
            "lifted_frames": self.lifted_frames, "max_lift_mm": round(self.max_lift_mm, 2),
            "locked_foot_frames": self.locked_frames, "max_lock_offset_mm": round(self.max_offset_mm, 2),
            "unreached_foot_frames": self.unreached_frames,
        }  # fmt: skip


@dataclass(frozen=True)
class Leg:
    """The three rotating parts of a leg and the Pose points the IK works on."""

    side: str
    thigh: str
    shank: str
    foot: str
    hip_point: int
    knee_point: int
    ankle_point: int


def legs(skeleton: Skeleton, pose: Pose) -> list[Leg]:
    """The legs of ``skeleton`` (thigh, shank and foot joints by side), or none it cannot name.

    ASF: bones ``lfemur``, ``ltibia``, ``lfoot``; a bone's Pose point is its
    end, so the hip is the femur's parent's end. BVH: the leg group's first
    three joints; a joint's Pose point is its own position.
    """
    groups = resolve_groups(skeleton).groups
    index = {n: i for i, n in enumerate(pose.names)}
    out = []
    for side in ("left", "right"):
        chain = [j for j in groups.get(f"{side}-leg", ()) if j in index]
        if len(chain) < 3:
            continue
        thigh, shank, foot = chain[:3]
        if pose.parents[index[shank]] != index[thigh] or pose.parents[index[foot]] != index[shank]:
            continue
        if skeleton.is_bvh:
            hip, knee, ankle = index[thigh], index[shank], index[foot]
        else:
            hip, knee, ankle = pose.parents[index[thigh]], index[thigh], index[shank]
        out.append(Leg(side=side, thigh=thigh, shank=shank, foot=foot, hip_point=hip, knee_point=knee, ankle_point=ankle))
    return out


def _smooth_lift(need: np.ndarray, half: int) -> np.ndarray:
    """A smooth curve >= ``need``: the running maximum over +-half frames, then its running mean over the same window."""
    if half <= 0 or need.size == 0:
        return need.copy()
    padded = np.pad(need, half, mode="edge")
    windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * half + 1)
    peak = windows.max(axis=1)
    padded = np.pad(peak, half, mode="edge")
    return np.lib.stride_tricks.sliding_window_view(padded, 2 * half + 1).mean(axis=1)


def lock_offsets(positions: np.ndarray, in_contact: np.ndarray, *, blend_frames: int) -> np.ndarray:
    """The horizontal offsets (T, 2) that hold one foot's contact points still (see the module docstring).

    Parameters
    ----------
    positions : array, shape (T, P, 2)
        Horizontal positions of the foot's points.
    in_contact : array of bool, shape (T, P)
    blend_frames : int
        Frames in which the offset returns to zero after a contact.
    """
    T = positions.shape[0]
    D = np.zeros((T, positions.shape[-1]))
    release = np.zeros(positions.shape[-1])
    since = 0
    for t in range(1, T):
        both = in_contact[t] & in_contact[t - 1]
        if in_contact[t].any():
            step = (positions[t, both] - positions[t - 1, both]).mean(axis=0) if both.any() else 0.0
            D[t] = D[t - 1] - step
            release, since = D[t].copy(), 0
        else:
            since += 1
            D[t] = release * max(0.0, 1.0 - since / max(blend_frames, 1))
    return D


def _euler_near(M: np.ndarray, order: str, reference: np.ndarray, *, intrinsic: bool) -> np.ndarray:
    """Euler angles (T, 3) in degrees of rotations (T, 3, 3), on the branch and turn nearest ``reference``."""
    if intrinsic:
        a = principal_euler(M, order)
    else:  # extrinsic x, y, z is intrinsic z, y, x: the angles in reverse
        a = principal_euler(M, order.upper()[::-1])[:, ::-1]
    b = a + np.array([180.0, 0.0, 180.0])
    b[:, 1] = 180.0 - a[:, 1]

    def near(x: np.ndarray) -> np.ndarray:
        return reference + (x - reference + 180.0) % 360.0 - 180.0

    a, b = near(a), near(b)
    pick_b = np.abs(b - reference).sum(axis=1) < np.abs(a - reference).sum(axis=1)
    return np.where(pick_b[:, None], b, a)


class _Writer:
    """Writes new global rotations of joints back into a motion's channels (ASF bones or BVH joints)."""

    def __init__(self, motion: Motion, values: np.ndarray) -> None:
        self.motion, self.values, self.sk = motion, values, motion.skeleton
        self.to_deg = 180.0 / np.pi if self.sk.units.angle == "rad" else 1.0
        self.col = {c: i for i, c in enumerate(motion.channels)}

    def axes(self, joint: str) -> tuple[str, bool]:
        """The joint's rotation order and whether it is intrinsic (BVH) or extrinsic (ASF)."""
        if self.sk.is_bvh:
            return self.sk.joint(joint).rotation_order, True
        return self.sk.bone(joint).axis_order, False

    def dof_axes(self, joint: str) -> list[str]:
        if self.sk.is_bvh:
            return list(self.sk.joint(joint).rotation_order)
        return [d[1].upper() for d in self.sk.bone(joint).dof if d.startswith("r")]

    def can_write(self, joint: str) -> bool:
        """Whether the joint's rotation can be set: every rotation dof a channel of the motion, 1 dof or a 3-axis order."""
        order, _ = self.axes(joint)
        dof = self.dof_axes(joint)
        return bool(dof) and (len(dof) == 1 or len(order) == 3) and all(self._channel(joint, a) in self.col for a in dof)

    def _channel(self, joint: str, axis: str) -> str:
        return f"{joint}.r{axis.lower()}"

    def rest(self, joint: str) -> np.ndarray:
        """``C`` of an ASF bone (identity on BVH)."""
        if self.sk.is_bvh:
            return np.eye(3)
        bone = self.sk.bone(joint)
        return euler_matrix(np.asarray(bone.axis) * self.to_deg, bone.axis_order)

    def hinge_axis(self, joint: str, parent_rotation: np.ndarray) -> np.ndarray | None:
        """World axis (T, 3) of a one-dof joint's rotation; None for a joint with more dof."""
        axes = self.dof_axes(joint)
        if len(axes) != 1:
            return None
        e = np.eye(3)["XYZ".index(axes[0])]
        return np.einsum("tij,j->ti", parent_rotation @ self.rest(joint), e)

    def write(self, joint: str, parent_rotation: np.ndarray, rotation: np.ndarray, frames: np.ndarray) -> None:
        """Set the joint's rotation channels in ``frames`` so its global rotation is ``rotation`` (T, 3, 3).

        A one-dof joint takes the angle of the rotation about its axis; a
        joint with fewer dof than its three axes keeps the angles it has
        (the others are lost, as the skeleton cannot express them).
        """
        if not frames.any():
            return
        order, intrinsic = self.axes(joint)
        dof = self.dof_axes(joint)
        C = self.rest(joint)
        local = np.swapaxes(parent_rotation[frames], -1, -2) @ rotation[frames]
        M = C.T @ local @ C
        if len(dof) == 1:
            i, j, k = {"X": (0, 1, 2), "Y": (1, 2, 0), "Z": (2, 0, 1)}[dof[0]]
            col = self.col[self._channel(joint, dof[0])]
            ref = self.values[frames, col] * self.to_deg
            angle = np.degrees(np.arctan2(M[:, k, j], M[:, j, j]))
            self.values[frames, col] = (ref + (angle - ref + 180.0) % 360.0 - 180.0) / self.to_deg
            return
        cols = {a: self.col.get(self._channel(joint, a)) for a in order}
        ref = np.zeros((int(frames.sum()), 3))
        for n, a in enumerate(order):
            if cols[a] is not None:
                ref[:, n] = self.values[frames, cols[a]] * self.to_deg
        angles = _euler_near(M, order, ref, intrinsic=intrinsic)
        for n, a in enumerate(order):
            if cols[a] is not None and a in dof:
                self.values[frames, cols[a]] = angles[:, n] / self.to_deg


def up_channel(skeleton: Skeleton, up: int) -> str | None:
    """The travel joint's translation channel along the up axis, if it has one."""
    return travel_channels(skeleton).get("t" + "xyz"[up])


def correct(
    motion: Motion,
    ground: Ground,
    *,
    lift: bool = True,
    lock: bool = True,
    editable: np.ndarray | None = None,
) -> Correction:
    """Raise the body out of the floor and lock planted feet (see the module docstring).

    Parameters
    ----------
    motion : Motion
        A complete motion on ``ground``'s skeleton.
    ground : Ground
    lift, lock : bool
        Which steps to apply.
    editable : array of bool, shape (n_frames, n_channels), optional
        Which values may change (reconstruction: only the filled ones); a
        leg is locked only in frames where its thigh, shank and foot
        channels are all editable. Default: every value.
    """
    if not np.isfinite(motion.values).all():
        raise DataError(f"motion {motion.name!r} has missing values: fill them before correcting contacts")
    values = np.array(motion.values)
    T = motion.n_frames
    if editable is None:
        editable = np.ones(values.shape, dtype=bool)
    mpu = ground.metres_per_unit
    notes: list[str] = []
    pose = forward_kinematics(motion)
    index = {n: i for i, n in enumerate(pose.names)}
    pts = [index[p] for p in ground.points]
    lifted, max_lift = 0, 0.0

    if lift and T:
        channel = up_channel(motion.skeleton, ground.up)
        col = motion.channels.index(channel) if channel in motion.channels else None
        if col is None or not editable[:, col].any():
            notes.append("the body's height cannot change here: below-floor frames are left as they are")
        else:
            lowest = heights_above_floor(pose.positions[:, pts], ground).min(axis=1)
            need = np.maximum(0.0, -lowest)
            need[~editable[:, col]] = 0.0
            if need.any():
                amount = _smooth_lift(need, int(round(LIFT_WINDOW / 2 * motion.fps)))
                amount[~editable[:, col]] = 0.0
                values[:, col] += amount / mpu
                pose = Pose(pose.names, pose.parents, pose.positions.copy(), pose.rotations)
                pose.positions[..., ground.up] += (amount / mpu)[:, None]
                lifted, max_lift = int((need > 0).sum()), float(amount.max() * 1000)

    locked, max_offset, unreached = 0, 0.0, 0
    if lock and T >= 2:
        writer = _Writer(motion, values)
        found = legs(motion.skeleton, pose)
        if len(found) < 2:
            notes.append(f"skeleton {motion.skeleton.name!r}: legs not recognised, feet are not locked")
        h = heights_above_floor(pose.positions[:, pts], ground)
        c = contacts(h, ground.rest, fps=motion.fps)
        horizontal = ground.horizontal
        for leg in found:
            if not all(writer.can_write(j) for j in (leg.thigh, leg.shank, leg.foot)):
                notes.append(f"{leg.side} leg: its rotation channels cannot be solved for, its foot is not locked")
                continue
            mine = [k for k, s in enumerate(ground.sides) if s == leg.side]
            offsets = lock_offsets(pose.positions[:, [pts[k] for k in mine]][..., horizontal], c[:, mine],
                                   blend_frames=int(round(BLEND_OUT * motion.fps)))  # fmt: skip
            cols = [writer.col[ch] for j in (leg.thigh, leg.shank, leg.foot)
                    for ch in (f"{j}.r{a.lower()}" for a in writer.dof_axes(j)) if ch in writer.col]  # fmt: skip
            allowed = editable[:, cols].all(axis=1)
            offsets[~allowed] = 0.0
            active = np.linalg.norm(offsets, axis=1) > 1e-9
            if not active.any():
                continue
            P, R = pose.positions, pose.rotations
            target = P[:, leg.ankle_point].copy()
            target[:, horizontal] += offsets
            thigh_i, shank_i, foot_i = index[leg.thigh], index[leg.shank], index[leg.foot]
            hinge = writer.hinge_axis(leg.shank, R[:, thigh_i])
            if hinge is None:  # a ball-joint knee bends in the plane of the leg
                u = P[:, leg.knee_point] - P[:, leg.hip_point]
                v = P[:, leg.ankle_point] - P[:, leg.knee_point]
                hinge = np.cross(u, v)
                straight = np.linalg.norm(hinge, axis=1) < 1e-9 * np.linalg.norm(u, axis=1) ** 2
                hinge[straight] = R[straight, thigh_i][:, :, 0]
            sol = two_bone_ik(P[:, leg.hip_point], P[:, leg.knee_point], P[:, leg.ankle_point], target, hinge)
            new_thigh = sol.thigh(R[:, thigh_i])
            new_shank = sol.shank(R[:, shank_i], hinge)
            writer.write(leg.thigh, R[:, pose.parents[thigh_i]], new_thigh, active)
            writer.write(leg.shank, new_thigh, new_shank, active)
            writer.write(leg.foot, new_shank, R[:, foot_i], active)  # the foot keeps its global orientation
            locked += int(active.sum())
            unreached += int((~sol.reached & active).sum())
            max_offset = max(max_offset, float(np.linalg.norm(offsets, axis=1).max() * mpu * 1000))
        if unreached:
            notes.append(f"{unreached} foot-frames out of the leg's reach: the foot was brought as close as the knee allows")
    return Correction(
        motion=motion.replace(values=values), lifted_frames=lifted, max_lift_mm=max_lift, locked_frames=locked,
        max_offset_mm=max_offset, unreached_frames=unreached, notes=tuple(notes),
    )  # fmt: skip

