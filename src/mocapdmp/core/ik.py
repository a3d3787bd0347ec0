"""Two-bone inverse kinematics (hip, knee, ankle) with a hinge knee, in closed form.

A leg is a thigh ``u = K - H`` from the hip ``H`` to the knee ``K`` and a
shank ``v = A - K`` from the knee to the ankle ``A``. The knee is a hinge
about a unit axis ``k`` through ``K``: bending it by ``phi`` turns the
shank into ``v' = Rot(k, phi) v``. The hip-ankle distance then depends on
``phi`` only,

    |u + Rot(k, phi) v|^2 = |u|^2 + |v|^2 + 2 (a cos phi + b sin phi + c),
    a = u.v - (k.u)(k.v),  b = u.(k x v),  c = (k.u)(k.v)

(Rodrigues), so the bend that gives the distance ``d = |T - H|`` to a
target ``T`` solves ``a cos phi + b sin phi = (d^2 - |u|^2 - |v|^2) / 2 - c``
exactly: ``phi = atan2(b, a) +- acos(.)``, the root nearer 0 (the smaller
change). The whole leg then turns about the hip by the smallest rotation
``Q`` that carries the bent ankle onto ``T``. New global rotations: thigh
``Q R_thigh``, shank ``Q Rot(k, phi) R_shank``. A target out of reach
(farther than the straightened leg, or nearer than the folded one) is
approached as close as the hinge allows, along the same direction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _unit(x: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(x, axis=-1, keepdims=True)
    return x / np.where(n > 0, n, 1.0)


def axis_angle_matrix(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) about unit ``axis`` (..., 3) by ``angle`` (...) radians (Rodrigues)."""
    k = _unit(np.asarray(axis, dtype=np.float64))
    angle = np.asarray(angle, dtype=np.float64)
    K = np.zeros(k.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2] = -k[..., 2], k[..., 1]
    K[..., 1, 0], K[..., 1, 2] = k[..., 2], -k[..., 0]
    K[..., 2, 0], K[..., 2, 1] = -k[..., 1], k[..., 0]
    s, c = np.sin(angle)[..., None, None], np.cos(angle)[..., None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation (..., 3, 3) that turns direction ``a`` (..., 3) into direction ``b``."""
    a, b = _unit(np.asarray(a, dtype=np.float64)), _unit(np.asarray(b, dtype=np.float64))
    axis = np.cross(a, b)
    s = np.linalg.norm(axis, axis=-1)
    c = np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)
    angle = np.arctan2(s, c)
    # opposite directions: any axis perpendicular to a
    perp = np.cross(a, np.where(np.abs(a[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]))
    axis = np.where((s < 1e-12)[..., None], perp, axis)
    return axis_angle_matrix(axis, np.where(s < 1e-12, np.where(c > 0, 0.0, np.pi), angle))


@dataclass(frozen=True)
class LegSolution:
    """What :func:`two_bone_ik` changes.

    Attributes
    ----------
    swing : ndarray, shape (T, 3, 3)
        ``Q``: the rotation of the whole leg about the hip.
    bend : ndarray, shape (T,)
        ``phi``: the extra knee rotation about the hinge axis, radians.
    knee, ankle : ndarray, shape (T, 3)
        The new knee and ankle positions.
    reached : ndarray of bool, shape (T,)
        Whether the ankle lies on the target (to 1e-9 of the leg's length).
    """

    swing: np.ndarray
    bend: np.ndarray
    knee: np.ndarray
    ankle: np.ndarray
    reached: np.ndarray

    def thigh(self, rotation: np.ndarray) -> np.ndarray:
        """The thigh's new global rotation (T, 3, 3) from its old one."""
        return self.swing @ rotation

    def shank(self, rotation: np.ndarray, hinge: np.ndarray) -> np.ndarray:
        """The shank's new global rotation from its old one and the hinge axis (T, 3) it bent about."""
        return self.swing @ axis_angle_matrix(hinge, self.bend) @ rotation


def two_bone_ik(
    hip: np.ndarray, knee: np.ndarray, ankle: np.ndarray, target: np.ndarray, hinge: np.ndarray, *, margin: float = 1e-6
) -> LegSolution:
    """Bend the knee about ``hinge`` and swing the leg about the hip so the ankle reaches ``target``.

    Parameters
    ----------
    hip, knee, ankle, target : array, shape (T, 3)
        World positions, any length unit.
    hinge : array, shape (T, 3)
        The knee's axis in world coordinates (need not be unit length).
    margin : float
        Fraction of the leg's length kept from full extension (a straight
        knee has no well-defined bend direction).

    Returns
    -------
    LegSolution
        See the module docstring; where ``target`` equals the ankle nothing changes.
    """
    H, K, A, T = (np.asarray(x, dtype=np.float64) for x in (hip, knee, ankle, target))
    k = _unit(np.asarray(hinge, dtype=np.float64))
    u, v = K - H, A - K
    lu, lv = np.linalg.norm(u, axis=-1), np.linalg.norm(v, axis=-1)
    d = np.linalg.norm(T - H, axis=-1)
    # the reachable distances, from the folded to the straight leg about this hinge
    ku, kv = np.sum(k * u, axis=-1), np.sum(k * v, axis=-1)
    a = np.sum(u * v, axis=-1) - ku * kv
    b = np.sum(u * np.cross(k, v), axis=-1)
    c = ku * kv
    R = np.hypot(a, b)
    base = lu**2 + lv**2 + 2 * c
    far, near = np.sqrt(np.maximum(base + 2 * R, 0)), np.sqrt(np.maximum(base - 2 * R, 0))
    span = lu + lv
    d_goal = np.clip(d, near + margin * span, far - margin * span)
    r = (d_goal**2 - base) / 2
    phi0 = np.arctan2(b, a)
    delta = np.arccos(np.clip(r / np.where(R > 0, R, 1.0), -1.0, 1.0))
    phi = np.stack([phi0 + delta, phi0 - delta], axis=-1)
    phi = (phi + np.pi) % (2 * np.pi) - np.pi
    bend = np.take_along_axis(phi, np.argmin(np.abs(phi), axis=-1)[..., None], axis=-1)[..., 0]
    # no change needed (or no hinge leverage): keep the knee as it is
    same = np.isclose(d, np.linalg.norm(A - H, axis=-1), rtol=0, atol=1e-12 * np.maximum(span, 1e-300)) | (R <= 0)
    bend = np.where(same, 0.0, bend)
    v_bent = np.einsum("tij,tj->ti", axis_angle_matrix(k, bend), v)
    Q = rotation_between(u + v_bent, T - H)
    new_knee = H + np.einsum("tij,tj->ti", Q, u)
    new_ankle = new_knee + np.einsum("tij,tj->ti", Q, v_bent)
    reached = np.linalg.norm(new_ankle - T, axis=-1) <= 1e-9 * np.maximum(span, 1.0)
    return LegSolution(swing=Q, bend=bend, knee=new_knee, ankle=new_ankle, reached=reached)
