"""Inverse dynamics of a motion on its MuJoCo body: what the muscles, the floor and no one must supply.

For a motion on a skeleton with a :class:`~mocapdmp.core.contacts.Ground`
(the floor and the feet, learned from training data):

1. **The body** (:func:`prepare_body`): :func:`mocapdmp.io.mjcf.build_body`
   (de Leva's masses, a hinge per rotational degree of freedom, a free
   root), compiled by MuJoCo with every constraint switched off
   (``mjDSBL_CONSTRAINT``: joint limits and MuJoCo's own contacts), so that
   ``mj_inverse`` gives exactly ``M(q) qacc + c(q, qvel)``, the generalised
   forces the motion needs.
2. **qpos, qvel, qacc** (:func:`trajectory`): qpos from the motion
   (:meth:`MjcfBody.qpos`), smoothed as the centre-of-mass residual is
   (:func:`mocapdmp.core.com.moving_average`, 5 frames; the root's
   quaternion component-wise, then normalised), then central differences
   with ``mj_differentiatePos`` (``qvel_t`` from ``q_{t-1}`` to ``q_{t+1}``,
   ``qacc_t`` the difference of the velocities from ``q_{t-1}`` to ``q_t``
   and ``q_t`` to ``q_{t+1}``). For the root's position and every hinge
   this is exact for a path quadratic in time. The first and last 3 frames
   have no estimate and are left out.
3. **The floor's contacts.** MuJoCo's soft contacts, run in inverse, turn a
   penetration depth into a force; motion capture gives no meaningful
   penetration (markers and bone ends sit above the sole), so the floor's
   forces are solved for instead: in each frame every foot point within
   40 mm of its rest height (the centre-of-mass residual's rule,
   :data:`mocapdmp.core.com.NEAR_FLOOR`) may be pushed, at the floor below
   it, by a force inside the friction cone (``mu`` 0.8, as a pyramid of
   :data:`PYRAMID_EDGES` edges inscribed in it). The forces are those that
   best supply the six generalised forces of the free root (least squares,
   forces in body weights and torques in body weight times standing
   height; non-negative least squares on the pyramid's edges, with a ``1e-6``
   ridge that spreads the load over the points).
4. **What is left**: the free root's generalised force minus what the
   floor gives is the *residual* (force in the world's axes, torque about
   the root in the root's frame); the hinges' generalised forces minus
   the contacts' share are the joint torques.

Units: newtons and newton-metres for a body of ``mass`` kg (70 by
default); the summaries (:class:`~mocapdmp.dynamics.summary.DynamicsSummary`)
divide by body weight ``m g``, body weight times the standing height
(:func:`mocapdmp.core.anthropometry.standing_height`) and by ``m`` (joint torques per kg),
so they do not depend on the mass chosen.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..core.anthropometry import DEFAULT_SEX, body_masses, standing_height
from ..core.com import FRICTION, GRAVITY, NEAR_FLOOR, WINDOW, ComResidual, com_residual, moving_average
from ..core.contacts import Ground, heights_above_floor
from ..core.errors import DataError, MocapDmpError
from ..core.kinematics import Pose, forward_kinematics
from ..core.motion import Motion
from ..core.nnls import RIDGE, friction_pyramid, nonnegative_least_squares
from ..core.skeleton import Skeleton
from ..io.mjcf import MjcfBody, build_body, format_mjcf
from .summary import DynamicsSummary

PYRAMID_EDGES = 16
"""Edges of the friction pyramid inscribed in the cone (its faces reach cos(pi/16) = 98% of the cone's radius)."""
DEFAULT_MASS = 70.0


class MissingDependencyError(MocapDmpError):
    """A package an optional feature needs is not installed."""


def require_mujoco() -> Any:
    """The ``mujoco`` module, or :class:`MissingDependencyError` with one line saying how to install it."""
    try:
        import mujoco
    except ImportError as exc:
        raise MissingDependencyError(
            f"dynamics needs the mujoco package, which cannot be imported ({exc}); install it with: pip install mujoco"
        ) from None
    return mujoco


@dataclass
class DynamicsBody:
    """A skeleton's MuJoCo body ready for inverse dynamics: the layout, the compiled model and what the floor needs."""

    layout: MjcfBody
    model: Any = field(repr=False)
    data: Any = field(repr=False)
    ground: Ground | None
    mass: float
    height: float
    site_ids: dict[str, int] = field(default_factory=dict)
    """MuJoCo site id of each foot point (its Pose name)."""
    site_bodies: dict[str, int] = field(default_factory=dict)
    """MuJoCo body id of each foot point's site."""

    @property
    def weight(self) -> float:
        return self.mass * GRAVITY


def prepare_body(skeleton: Skeleton, ground: Ground | None, *, mass: float = DEFAULT_MASS, sex: str = DEFAULT_SEX) -> DynamicsBody:
    """Build and compile ``skeleton``'s body with its constraints off (see the module docstring)."""
    mujoco = require_mujoco()
    points = tuple(ground.points) if ground is not None else ()
    layout = build_body(skeleton, body_masses(skeleton, mass, sex=sex), floor=None if ground is None else ground.floor,
                        foot_points=points)  # fmt: skip
    try:
        model = mujoco.MjModel.from_xml_string(format_mjcf(layout))
    except ValueError as exc:  # MuJoCo's compiler refuses the body: a bug in the layout, said in one line
        raise DataError(f"MuJoCo cannot compile the body of skeleton {skeleton.name!r}: {exc}".replace("\n", " ")) from None
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    data = mujoco.MjData(model)
    body = DynamicsBody(layout=layout, model=model, data=data, ground=ground, mass=float(mass), height=standing_height(skeleton))
    for s in layout.sites:
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, s.name)
        body.site_ids[s.point] = sid
        body.site_bodies[s.point] = int(model.site_bodyid[sid])
    return body


def trajectory(model: Any, qpos: np.ndarray, fps: float, window: int = WINDOW) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Smoothed qpos, qvel and qacc of a MuJoCo model's qpos path (T, nq) (see the module docstring), and which frames have them (T,).

    Each free or ball joint's quaternion is averaged component-wise and
    normalised (the path's quaternions must be sign-continuous, as
    :meth:`MjcfBody.qpos` makes them).
    """
    mujoco = require_mujoco()
    m = model
    q = np.asarray(qpos, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != m.nq:
        raise DataError(f"qpos must have shape (n_frames, {m.nq}), got {q.shape}")
    T = q.shape[0]
    qs = moving_average(q, window)
    for j in range(m.njnt):
        kind = int(m.jnt_type[j])
        if kind in (int(mujoco.mjtJoint.mjJNT_FREE), int(mujoco.mjtJoint.mjJNT_BALL)):
            a = int(m.jnt_qposadr[j]) + (3 if kind == int(mujoco.mjtJoint.mjJNT_FREE) else 0)
            with np.errstate(invalid="ignore"):
                qs[:, a : a + 4] /= np.linalg.norm(qs[:, a : a + 4], axis=1, keepdims=True)
    ok = np.isfinite(qs).all(axis=1)
    valid = np.zeros(T, dtype=bool)
    if T >= 3:
        valid[1:-1] = ok[:-2] & ok[1:-1] & ok[2:]
    dt = 1.0 / float(fps)
    qvel = np.full((T, m.nv), np.nan)
    qacc = np.full((T, m.nv), np.nan)
    back, ahead, span = np.zeros(m.nv), np.zeros(m.nv), np.zeros(m.nv)
    for t in np.flatnonzero(valid):
        mujoco.mj_differentiatePos(m, back, dt, qs[t - 1], qs[t])
        mujoco.mj_differentiatePos(m, ahead, dt, qs[t], qs[t + 1])
        mujoco.mj_differentiatePos(m, span, 2 * dt, qs[t - 1], qs[t + 1])
        qvel[t] = span
        qacc[t] = (ahead - back) / dt
    return qs, qvel, qacc, valid


def generalised_forces(model: Any, data: Any, qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray) -> np.ndarray:
    """``mj_inverse``'s generalised forces per frame (T, nv); NaN for a frame with a non-finite input.

    With the model's constraints off (as :func:`prepare_body` compiles it)
    this is ``M(q) qacc + c(q, qvel)``: what the joints (and the free root)
    must supply for the motion.
    """
    T = qpos.shape[0]
    out = np.full((T, model.nv), np.nan)
    for t in range(T):
        qfrc = _inverse_at(model, data, qpos[t], qvel[t], qacc[t])
        if qfrc is not None:
            out[t] = qfrc
    return out


def _inverse_at(model: Any, data: Any, qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray) -> np.ndarray | None:
    """``mj_inverse`` at one state (``data`` then holds its kinematics); None for a non-finite input."""
    if not (np.isfinite(qpos).all() and np.isfinite(qvel).all() and np.isfinite(qacc).all()):
        return None
    mujoco = require_mujoco()
    data.qpos[:], data.qvel[:], data.qacc[:] = qpos, qvel, qacc
    mujoco.mj_inverse(model, data)
    return np.array(data.qfrc_inverse)


@dataclass(frozen=True)
class Dynamics:
    """The inverse dynamics of one motion, frame by frame (see the module docstring).

    Attributes
    ----------
    name : str
    fps, mass, height : float
        Frame rate; the body's mass (kg) and standing height (m).
    valid : ndarray of bool, shape (T,)
        Frames with an estimate.
    residual_force : ndarray, shape (T, 3)
        Newtons, MuJoCo's world axes (Z up).
    residual_torque : ndarray, shape (T, 3)
        Newton-metres about the root, in the root's frame.
    grf : ndarray, shape (T, 3)
        The floor's total force, newtons, world axes.
    contacts : ndarray of bool, shape (T, P)
        Which foot points (``points``) the floor may push.
    points : tuple of str
    joint_torque : ndarray, shape (T, n_hinges)
        Newton-metres, one column per hinge (``hinges``).
    hinges, channels : tuple of str
        Each hinge's name (``lfemur_rx``) and the channel it plays (``lfemur.rx``).
    com : ComResidual or None
        The centre-of-mass residual of the same motion (None without a floor).
    """

    name: str
    fps: float
    mass: float
    height: float
    valid: np.ndarray = field(repr=False)
    residual_force: np.ndarray = field(repr=False)
    residual_torque: np.ndarray = field(repr=False)
    grf: np.ndarray = field(repr=False)
    contacts: np.ndarray = field(repr=False)
    points: tuple[str, ...]
    joint_torque: np.ndarray = field(repr=False)
    hinges: tuple[str, ...]
    channels: tuple[str, ...]
    com: ComResidual | None = field(default=None, repr=False)

    @property
    def weight(self) -> float:
        return self.mass * GRAVITY

    @property
    def residual_bw(self) -> np.ndarray:
        """|residual force| per frame in body weights (NaN without an estimate)."""
        return np.where(self.valid, np.linalg.norm(self.residual_force, axis=1) / self.weight, np.nan)

    @property
    def residual_torque_bwh(self) -> np.ndarray:
        """|residual torque| per frame in body weight times standing height."""
        return np.where(self.valid, np.linalg.norm(self.residual_torque, axis=1) / (self.weight * self.height), np.nan)

    def joint_torques_by_bone(self) -> dict[str, np.ndarray]:
        """Per bone (the channel's joint), the magnitude of its hinge torques per frame, N m/kg."""
        groups: dict[str, list[int]] = {}
        for i, c in enumerate(self.channels):
            groups.setdefault(c.rsplit(".", 1)[0], []).append(i)
        return {b: np.linalg.norm(self.joint_torque[:, idx], axis=1) / self.mass for b, idx in groups.items()}

    def summary(self) -> DynamicsSummary:
        v = self.valid
        n = int(v.sum())
        nan = float("nan")
        if n == 0:
            return DynamicsSummary(n, *([nan] * 11))

        def mean_p95(x: np.ndarray) -> tuple[float, float]:
            x = x[np.isfinite(x)]
            return (float(x.mean()), float(np.percentile(x, 95))) if x.size else (nan, nan)

        r = mean_p95(self.residual_bw[v])
        tq = mean_p95(self.residual_torque_bwh[v])
        grf = self.grf[v, 2] / self.weight
        per_kg = np.abs(self.joint_torque[v]) / self.mass
        jt = (float(per_kg.mean()), float(np.percentile(per_kg, 95))) if per_kg.size else (nan, nan)
        com = (self.com.mean, self.com.p95) if self.com is not None else (nan, nan)
        joints = {b: float(np.percentile(x[v], 95)) for b, x in self.joint_torques_by_bone().items()}
        return DynamicsSummary(
            frames=n, residual_mean_bw=r[0], residual_p95_bw=r[1], residual_torque_mean_bwh=tq[0],
            residual_torque_p95_bwh=tq[1], com_residual_mean_bw=com[0], com_residual_p95_bw=com[1],
            grf_mean_bw=float(grf.mean()), grf_peak_bw=float(grf.max()), joint_torque_mean_nm_kg=jt[0],
            joint_torque_p95_nm_kg=jt[1], contact_fraction=float(self.contacts[v].any(axis=1).mean()), joints=joints,
        )  # fmt: skip


def inverse_dynamics(
    body: DynamicsBody,
    qpos: np.ndarray,
    qvel: np.ndarray,
    qacc: np.ndarray,
    *,
    contacts: np.ndarray | None = None,
    mu: float = FRICTION,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per frame: the generalised forces left after the floor's contacts, each contact point's force, and the total.

    Parameters
    ----------
    qpos, qvel, qacc : ndarray, shape (T, nq), (T, nv), (T, nv)
        Frames with a non-finite entry give NaN.
    contacts : ndarray of bool, shape (T, P), optional
        Which foot points (:attr:`Ground.points` order) the floor may push in each frame.

    Returns
    -------
    qfrc : ndarray, shape (T, nv)
        ``mj_inverse``'s generalised forces minus the contacts'.
    forces : ndarray, shape (T, P, 3)
        Each foot point's force from the floor, newtons, world axes.
    inverse : ndarray, shape (T, nv)
        ``mj_inverse``'s generalised forces (no contacts).
    """
    mujoco = require_mujoco()
    m, d = body.model, body.data
    T = qpos.shape[0]
    points = tuple(body.ground.points) if body.ground is not None else ()
    P = len(points)
    contacts = np.zeros((T, P), dtype=bool) if contacts is None else np.asarray(contacts, dtype=bool)
    if contacts.shape != (T, P):
        raise DataError(f"contacts must have shape ({T}, {P}), got {contacts.shape}")
    inverse = np.full((T, m.nv), np.nan)
    jac = np.zeros((T, P, 3, m.nv))
    jacp = np.zeros((3, m.nv))
    floor = body.layout.floor
    for t in range(T):
        qfrc = _inverse_at(m, d, qpos[t], qvel[t], qacc[t])
        if qfrc is None:
            continue
        inverse[t] = qfrc
        for k in np.flatnonzero(contacts[t]):
            p = np.array(d.site_xpos[body.site_ids[points[k]]])
            p[2] = floor  # the sole: the floor below the foot point
            mujoco.mj_jac(m, d, jacp, None, p, body.site_bodies[points[k]])
            jac[t, k] = jacp
    forces = np.zeros((T, P, 3))
    rows = np.flatnonzero(np.isfinite(inverse).all(axis=1) & contacts.any(axis=1)) if P else np.zeros(0, dtype=int)
    if rows.size:
        edges = friction_pyramid(mu, PYRAMID_EDGES)
        E = len(edges)
        W = np.concatenate([np.full(3, 1.0 / body.weight), np.full(3, 1.0 / (body.weight * body.height))])
        # columns: each contact point's pyramid edges as generalised forces of the free root, per body weight of push;
        # a point the floor may not push has zero columns
        root = jac[rows][..., :6]  # (F, P, 3, 6)
        A = np.einsum("fpci,ec->fipe", root, edges).reshape(len(rows), 6, P * E) * body.weight
        A *= (W[None, :, None]) * np.repeat(contacts[rows], E, axis=1)[:, None, :]
        lam = nonnegative_least_squares(A, W[None, :] * inverse[rows, :6], RIDGE)
        forces[rows] = np.einsum("fpe,ec->fpc", lam.reshape(len(rows), P, E), edges) * body.weight
    out = inverse - np.einsum("tpcn,tpc->tn", jac, forces)
    return out, forces, inverse


def contact_candidates(pose: Pose, ground: Ground, near: float = NEAR_FLOOR) -> np.ndarray:
    """Which foot points (T, P) of a motion's forward kinematics are within ``near`` of their rest height (the floor may push them)."""
    index = {n: i for i, n in enumerate(pose.names)}
    h = heights_above_floor(pose.positions[:, [index[p] for p in ground.points]], ground)
    return h - np.asarray(ground.rest)[None, :] < near


def analyse(
    motion: Motion,
    ground: Ground | None,
    *,
    body: DynamicsBody | None = None,
    mass: float = DEFAULT_MASS,
    sex: str = DEFAULT_SEX,
    mu: float = FRICTION,
    window: int = WINDOW,
) -> Dynamics:
    """The inverse dynamics of ``motion`` (see the module docstring); ``body`` reuses a prepared body of its skeleton.

    Without a ground (a skeleton whose feet are unknown) the floor gives nothing: all of the external force is residual.
    """
    if motion.n_frames == 0:
        raise DataError(f"motion {motion.name!r} has no frames")
    if body is None:
        body = prepare_body(motion.skeleton, ground, mass=mass, sex=sex)
    pose = forward_kinematics(motion)
    qpos = body.layout.qpos(motion, pose)
    qs, qvel, qacc, valid = trajectory(body.model, qpos, motion.fps, window)
    cand = contact_candidates(pose, ground) if ground is not None else np.zeros((motion.n_frames, 0), dtype=bool)
    qfrc, forces, _ = inverse_dynamics(body, qs, qvel, qacc, contacts=cand, mu=mu)
    valid = valid & np.isfinite(qfrc).all(axis=1)
    hinges = body.layout.hinges
    com = com_residual(motion, ground, masses=body.layout.masses, mu=mu, window=window, pose=pose) if ground is not None else None
    return Dynamics(
        name=motion.name, fps=motion.fps, mass=body.mass, height=body.height, valid=valid,
        residual_force=qfrc[:, 0:3], residual_torque=qfrc[:, 3:6], grf=forces.sum(axis=1), contacts=cand,
        points=tuple(ground.points) if ground is not None else (), joint_torque=qfrc[:, 6:],
        hinges=tuple(h.name for h in hinges), channels=tuple(h.channel for h in hinges), com=com,
    )  # fmt: skip


def summarise(motions: Sequence[Motion], ground: Ground | None, **kwargs: Any) -> list[DynamicsSummary]:
    """:meth:`Dynamics.summary` of each motion (one body per skeleton, built once)."""
    bodies: dict[int, DynamicsBody] = {}
    out = []
    for m in motions:
        key = id(m.skeleton)
        if key not in bodies:
            bodies[key] = prepare_body(m.skeleton, ground, **{k: v for k, v in kwargs.items() if k in ("mass", "sex")})
        out.append(analyse(m, ground, body=bodies[key], **{k: v for k, v in kwargs.items() if k in ("mu", "window")}).summary())
    return out
