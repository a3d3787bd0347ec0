"""Forward kinematics of ASF/AMC motions: joint positions per frame.

The Acclaim convention: bone ``b`` has a rest frame ``C_b`` (its ``axis``
Euler angles, in its axis order, as extrinsic rotations: ``XYZ`` means
``Rz Ry Rx``) and a motion rotation ``M_b`` from its dof values in the same
order. Its global rotation is

    R_b = R_parent C_b M_b C_b^-1

and its end lies at ``start_b + R_b (direction_b * length_b)``, where
``start_b`` is the parent's end (the root's position for the root's
children). The root's position is ``(TX, TY, TZ)`` plus its rest
position, its rotation ``C_root M_root C_root^-1`` from its orientation and
``RX RY RZ``. Positions are in the ASF's length unit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from .motion import Motion
from .skeleton import Skeleton

Frames = np.ndarray


@dataclass(frozen=True)
class Pose:
    """Joint positions and rotations over time.

    Attributes
    ----------
    names : tuple of str
        ``root``, then every bone (its *end* point), in topological order.
    parents : tuple of int
        Index of each joint's parent in ``names`` (-1 for the root).
    positions : ndarray, shape (n_frames, n_joints, 3)
    rotations : ndarray, shape (n_frames, n_joints, 3, 3)
        Global rotation of each bone (the root's for the root).
    """

    names: tuple[str, ...]
    parents: tuple[int, ...]
    positions: np.ndarray
    rotations: np.ndarray


def euler_matrix(angles_deg: np.ndarray, order: str) -> np.ndarray:
    """Rotation matrices (..., 3, 3) from Euler angles (..., 3) in degrees, extrinsic, in ``order``.

    ``angles_deg[..., i]`` is the angle about axis ``order[i]``.
    """
    angles = np.asarray(angles_deg, dtype=np.float64)
    shape = angles.shape[:-1]
    r = Rotation.from_euler(order.lower(), angles.reshape(-1, 3), degrees=True)
    return r.as_matrix().reshape(shape + (3, 3))


def _dof_angles(motion: Motion, bone: str, dofs: tuple[str, ...], order: str, scale: float) -> np.ndarray:
    """(T, 3) rotation angles in degrees about the axes of ``order`` (0 for a missing dof)."""
    T = motion.n_frames
    out = np.zeros((T, 3))
    for axis_i, axis in enumerate(order.lower()):
        name = f"r{axis}"
        for d in dofs:
            if d.lower() == name:
                out[:, axis_i] = motion.column(f"{bone}.{d}") * scale
    return out


def forward_kinematics(motion: Motion) -> Pose:
    """Joint positions of every frame of a complete motion (see the module docstring)."""
    sk: Skeleton = motion.skeleton
    T = motion.n_frames
    to_deg = 180.0 / np.pi if sk.units.angle == "rad" else 1.0
    order = sk.topological_order()
    index = {name: i for i, name in enumerate(order)}
    parents = tuple(-1 if n == "root" else index[sk.parents[n]] for n in order)
    positions = np.zeros((T, len(order), 3))
    rotations = np.zeros((T, len(order), 3, 3))

    # root
    root_rot_order = "".join(d[1].lower() for d in sk.root.order if d.upper().startswith("R"))
    root_rot_order = root_rot_order if len(root_rot_order) == 3 else sk.root.axis.lower()
    C = euler_matrix(np.asarray(sk.root.orientation) * to_deg, sk.root.axis)
    M = euler_matrix(_dof_angles(motion, "root", sk.root.order, root_rot_order, to_deg), root_rot_order)
    rotations[:, 0] = C @ M @ C.T
    trans = np.zeros((T, 3))
    for i, axis in enumerate("XYZ"):
        if f"root.T{axis}" in motion.channels:
            trans[:, i] = motion.column(f"root.T{axis}")
    positions[:, 0] = trans + np.asarray(sk.root.position)

    for name in order[1:]:
        i = index[name]
        p = parents[i]
        bone = sk.bone(name)
        C = euler_matrix(np.asarray(bone.axis) * to_deg, bone.axis_order)
        if any(d.startswith("r") for d in bone.dof):
            M = euler_matrix(_dof_angles(motion, name, bone.dof, bone.axis_order, to_deg), bone.axis_order)
            local = C @ M @ C.T
        else:
            local = np.broadcast_to(np.eye(3), (T, 3, 3))
        rotations[:, i] = rotations[:, p] @ local
        start = positions[:, p]
        vec = np.asarray(bone.direction, dtype=np.float64) * bone.length
        positions[:, i] = start + np.einsum("tij,j->ti", rotations[:, i], vec)
    return Pose(names=order, parents=parents, positions=positions, rotations=rotations)


def local_rotations(motion: Motion) -> tuple[tuple[str, ...], np.ndarray]:
    """Each joint's rotation relative to its parent, (T, n_joints, 3, 3), with identity rest orientations.

    This is ``C_b M_b C_b^-1`` for a bone (the root: its global rotation), what
    a BVH joint whose rest pose is axis-aligned must rotate by.
    """
    pose = forward_kinematics(motion)
    R = pose.rotations
    local = np.empty_like(R)
    local[:, 0] = R[:, 0]
    for i, p in enumerate(pose.parents):
        if p >= 0:
            local[:, i] = np.swapaxes(R[:, p], -1, -2) @ R[:, i]
    return pose.names, local
