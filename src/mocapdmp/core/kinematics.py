"""Forward kinematics of ASF/AMC and BVH motions: joint positions per frame.

:func:`forward_kinematics` dispatches on the skeleton's kind.

BVH: joint ``j`` has a local position ``p_j`` (its OFFSET, with the
components its position channels name replaced by their values) and a local
rotation ``L_j`` (its rotation channels, intrinsic, in file order: ``Zrotation
Xrotation Yrotation`` is ``Rz Rx Ry``). Its global rotation and position are

    R_j = R_parent L_j,    x_j = x_parent + R_parent p_j

(the ROOT: ``R = L``, ``x = p``); an End Site is a joint without channels.
Positions are in the file's length unit.

ASF, the Acclaim convention: bone ``b`` has a rest frame ``C_b`` (its ``axis``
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

from .errors import DataError
from .motion import Motion
from .rotations import euler_to_matrix as _intrinsic_matrix
from .rotations import matrix_to_euler
from .skeleton import Skeleton, root_chain

Frames = np.ndarray


@dataclass(frozen=True)
class Pose:
    """Joint positions and rotations over time.

    Attributes
    ----------
    names : tuple of str
        ASF: ``root``, then every bone (its *end* point), in topological
        order. BVH: every joint (at its own position) and End Site, in file
        order.
    parents : tuple of int
        Index of each joint's parent in ``names`` (-1 for the root).
    positions : ndarray, shape (n_frames, n_joints, 3)
    rotations : ndarray, shape (n_frames, n_joints, 3, 3)
        Global rotation of each bone (the root's for the root); BVH: of each
        joint's frame (an End Site's is its parent's).
    """

    names: tuple[str, ...]
    parents: tuple[int, ...]
    positions: np.ndarray
    rotations: np.ndarray


def euler_matrix(angles_deg: np.ndarray, order: str) -> np.ndarray:
    """Rotation matrices (..., 3, 3) from Euler angles (..., 3) in degrees, extrinsic, in ``order``.

    ``angles_deg[..., i]`` is the angle about axis ``order[i]``.
    """
    # extrinsic x, y, z is intrinsic z, y, x: the same matrix R = Rz Ry Rx, angles in reverse
    angles = np.asarray(angles_deg, dtype=np.float64)
    return _intrinsic_matrix(angles[..., ::-1], order.upper()[::-1])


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
    """Joint positions of every frame (see the module docstring).

    ASF motions must be complete; on BVH a channel the motion lacks takes
    its rest value (the OFFSET component, or 0 degrees).
    """
    if motion.skeleton.is_bvh:
        return _bvh_forward_kinematics(motion)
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


def bvh_local_transforms(motion: Motion) -> tuple[np.ndarray, np.ndarray]:
    """Each BVH joint's local position and rotation, in :attr:`Skeleton.joints` order.

    Returns
    -------
    positions : ndarray, shape (n_frames, n_joints, 3)
        The OFFSET with the position channels' components replaced.
    rotations : ndarray, shape (n_frames, n_joints, 3, 3)
        From the rotation channels (identity for none).
    """
    sk = motion.skeleton
    if not sk.is_bvh:
        raise DataError(f"skeleton {sk.name!r} is not a BVH skeleton")
    T = motion.n_frames
    have = {c: i for i, c in enumerate(motion.channels)}
    positions = np.empty((T, len(sk.joints), 3))
    rotations = np.empty((T, len(sk.joints), 3, 3))
    for n, joint in enumerate(sk.joints):
        positions[:, n] = joint.offset
        angles = np.zeros((T, len(joint.rotation_order)))
        k = 0
        for keyword, dof in zip(joint.channels, joint.dof):
            col = have.get(f"{joint.name}.{dof}")
            if dof.startswith("t"):
                if col is not None:
                    positions[:, n, "XYZ".index(keyword[0])] = motion.values[:, col]
            else:
                if col is not None:
                    angles[:, k] = motion.values[:, col]
                k += 1
        rotations[:, n] = _intrinsic_matrix(angles, joint.rotation_order) if k else np.eye(3)
    return positions, rotations


def _bvh_forward_kinematics(motion: Motion) -> Pose:
    sk = motion.skeleton
    names = tuple(j.name for j in sk.joints)
    index = {n: i for i, n in enumerate(names)}
    parents = tuple(-1 if j.parent is None else index[j.parent] for j in sk.joints)
    local_p, local_R = bvh_local_transforms(motion)
    positions = np.empty_like(local_p)
    rotations = np.empty_like(local_R)
    for n, p in enumerate(parents):  # file order has every parent first
        if p < 0:
            positions[:, n] = local_p[:, n]
            rotations[:, n] = local_R[:, n]
        else:
            positions[:, n] = positions[:, p] + np.einsum("tij,tj->ti", rotations[:, p], local_p[:, n])
            rotations[:, n] = rotations[:, p] @ local_R[:, n]
    return Pose(names=names, parents=parents, positions=positions, rotations=rotations)


def merge_root_chain(motion: Motion) -> Motion:
    """Move the motion of the joints above the body root into the body root; they are left at rest.

    Bandai-Namco files put a ``joint_Root`` above ``Hips``; most leave it at
    rest and move ``Hips``, two of eighteen move both. After this the body
    root (:func:`mocapdmp.core.skeleton.body_root`) carries the whole travel
    and turn of every motion on the skeleton, and every joint keeps its
    global position and rotation (to float rounding): with ``G`` the
    carriers' transform and ``G0`` its rest (their OFFSETs, no rotation),
    the body root's new local transform is ``G0^-1 G B``. Its Euler angles
    stay continuous and start on the branch of its first frame.

    A motion whose carriers are at rest already is returned unchanged; a
    body root without its three position and three rotation channels
    (all in the motion) cannot carry the travel and is an error.
    """
    sk = motion.skeleton
    chain = root_chain(sk)
    if len(chain) < 2:
        return motion
    body = sk.joint(chain[-1])
    carriers = [sk.joint(n) for n in chain[:-1]]
    have = {c: i for i, c in enumerate(motion.channels)}
    body_cols = [f"{body.name}.{d}" for d in body.dof]
    if sorted(body.position_axes) != list("XYZ") or len(body.rotation_order) != 3:
        raise DataError(
            f"body root {body.name!r} needs three position and three rotation channels to carry the travel"
        )
    if any(c not in have for c in body_cols):
        raise DataError(f"motion {motion.name!r} lacks channels of its body root {body.name!r}")
    values = np.array(motion.values)
    at_rest = True
    for j in carriers:
        for keyword, dof in zip(j.channels, j.dof):
            col = have.get(f"{j.name}.{dof}")
            if col is None:
                continue
            rest = j.offset["XYZ".index(keyword[0])] if dof.startswith("t") else 0.0
            at_rest = at_rest and bool(np.all(values[:, col] == rest))
    if at_rest:
        return motion
    local_p, local_R = bvh_local_transforms(motion)
    index = {j.name: i for i, j in enumerate(sk.joints)}
    T = motion.n_frames
    G_R = np.broadcast_to(np.eye(3), (T, 3, 3)).copy()
    G_p = np.zeros((T, 3))
    rest_p = np.zeros(3)
    for j in carriers:
        n = index[j.name]
        G_p = G_p + np.einsum("tij,tj->ti", G_R, local_p[:, n])
        G_R = G_R @ local_R[:, n]
        rest_p = rest_p + np.asarray(j.offset)
    b = index[body.name]
    new_R = G_R @ local_R[:, b]
    new_p = np.einsum("tij,tj->ti", G_R, local_p[:, b]) + G_p - rest_p
    rot_cols = [have[f"{body.name}.r{a.lower()}"] for a in body.rotation_order]
    values[:, rot_cols] = matrix_to_euler(new_R, body.rotation_order, start=values[0, rot_cols] if T else None)
    for a in "XYZ":
        values[:, have[f"{body.name}.t{a.lower()}"]] = new_p[:, "XYZ".index(a)]
    for j in carriers:
        for keyword, dof in zip(j.channels, j.dof):
            col = have.get(f"{j.name}.{dof}")
            if col is not None:
                values[:, col] = j.offset["XYZ".index(keyword[0])] if dof.startswith("t") else 0.0
    return motion.replace(values=values)
