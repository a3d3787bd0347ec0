"""Root motion as modelled channels: travel in the body frame, integrated back on output.

With ``--root learned`` a model also learns, per frame, the root's height
(``root.TY``), its forward and sideways speed in the body frame
(``root.forward``, ``root.sideways``, in the skeleton's length unit per
second) and its yaw rate (``root.yaw_rate``, degrees per second). Speeds in
the body frame repeat from step to step however the subject turned, so a
DMP can learn them; on output they are integrated into ``root.TX``,
``root.TZ`` and the heading, so the character moves through space.

CMU skeletons are Y-up and face +Z at rest: the heading is the angle of
the root's forward axis ``R (0, 0, 1)`` in the horizontal plane,
``psi = atan2(f_x, f_z)``.
"""

from __future__ import annotations

import numpy as np

from ..core.kinematics import euler_matrix
from ..core.motion import Motion

DERIVED = ("root.forward", "root.sideways", "root.yaw_rate")
"""Channels computed from the root's translation and rotation."""

ROOT_MODES = ("in-place", "learned")


def _root_rotation(motion: Motion) -> np.ndarray:
    sk = motion.skeleton
    to_deg = 180.0 / np.pi if sk.units.angle == "rad" else 1.0
    order = "".join(d[1] for d in sk.root.order if d.upper().startswith("R")) or "XYZ"
    angles = np.zeros((motion.n_frames, 3))
    for i, axis in enumerate(order.upper()):
        name = f"root.R{axis}"
        if name in motion.channels:
            angles[:, i] = motion.column(name) * to_deg
    return euler_matrix(angles, order)


def heading(motion: Motion) -> np.ndarray:
    """The root's heading over time, radians, unwrapped, shape (T,)."""
    f = _root_rotation(motion) @ np.array([0.0, 0.0, 1.0])
    return np.unwrap(np.arctan2(f[:, 0], f[:, 2]))


def root_features(motion: Motion) -> np.ndarray:
    """``(forward, sideways, yaw_rate)`` per frame, shape (T, 3); see the module docstring."""
    psi = heading(motion)
    x, z = motion.column("root.TX"), motion.column("root.TZ")
    dt = 1.0 / motion.fps
    vx = np.gradient(x, dt, edge_order=2) if x.size >= 3 else np.zeros_like(x)
    vz = np.gradient(z, dt, edge_order=2) if z.size >= 3 else np.zeros_like(z)
    forward = vx * np.sin(psi) + vz * np.cos(psi)
    sideways = vx * np.cos(psi) - vz * np.sin(psi)
    yaw = np.degrees(np.gradient(psi, dt, edge_order=2)) if psi.size >= 3 else np.zeros_like(psi)
    return np.stack([forward, sideways, yaw], axis=1)


def integrate(features: np.ndarray, fps: float, *, x0: float, z0: float, psi0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions ``x, z`` and heading ``psi`` (radians) from body-frame speeds and yaw rate (trapezoids)."""
    dt = 1.0 / fps
    forward, sideways, yaw = features[:, 0], features[:, 1], np.radians(features[:, 2])
    psi = psi0 + np.concatenate([[0.0], np.cumsum(0.5 * (yaw[1:] + yaw[:-1]) * dt)])
    vx = forward * np.sin(psi) + sideways * np.cos(psi)
    vz = forward * np.cos(psi) - sideways * np.sin(psi)
    x = x0 + np.concatenate([[0.0], np.cumsum(0.5 * (vx[1:] + vx[:-1]) * dt)])
    z = z0 + np.concatenate([[0.0], np.cumsum(0.5 * (vz[1:] + vz[:-1]) * dt)])
    return x, z, psi
