r"""Balance: the constraints' dynamics term, the share of the body's momentum no floor contact could give.

Feet on the floor and within the joint limits are not enough for a body to
perform a motion: the whole body's momentum changes only by the forces of
the floor and gravity, and the floor can push only through the feet that
are planted, inside a friction cone. Measured from outside (MuJoCo's root
residual, :mod:`mocapdmp.dynamics`), a motion whose feet the constraints
held still could ask more of the root than the free output did, because
its centre of pressure left the feet (docs/benchmarks.md, dynamics and
tune_constraints). This term puts that measurement's model inside the
constraints, in the form that has an exact gradient.

For frames ``t`` with a full filter window (at most :data:`RATE` a second), with the body as point masses
``m_e`` (de Leva's segments, :func:`~mocapdmp.core.anthropometry.body_masses`,
each at its centre of mass along its bone) at ``q_e(t)`` (metres):

1. ``a_e(t)``: the 5-frame moving average, then a central second difference,
   at the frame rate (the measurement's filter,
   :func:`mocapdmp.core.com.smoothed_derivatives`; one 7-tap kernel); above
   :data:`RATE` frames a second, the same on the path sampled at that rate
   (:func:`acceleration_kernel`'s ``spacing``: a 120 fps motion is judged
   every 4th frame, as at 30 fps);
2. the wrench the body needs about its centre of mass ``c(t)``:
   ``F = sum m_e (a_e - g)``, ``M = sum m_e (q_e - c) x (a_e - g)``
   (point masses: the segments' own spin is left out);
3. the floor's: at each foot point ``k`` that the movement's contact pattern
   has planted in frame ``t`` (``planted > 0``), at the floor below it
   (``s_k``), a force ``f_k = m g sum_j lambda_kj e_j`` on the
   :data:`EDGES` edges ``e_j`` of the friction pyramid (``mu`` 0.8),
   ``lambda >= 0``; its wrench ``(sum f_k, sum (s_k - c) x f_k)``;
4. the residual ``r(t) = W (w - w_floor)``, forces in body weights and
   torques in body weight times standing height (as the measurement), with
   ``lambda`` the non-negative least squares optimum
   (:func:`~mocapdmp.core.nnls.nonnegative_least_squares`, ridge :data:`BALANCE_RIDGE`).

The term is the mean over those frames of ``2 delta^2 (sqrt(1 + J / delta^2) - 1)``
(pseudo-Huber: about ``J`` for a small residual, growing as ``|r|`` beyond
``delta`` = :data:`ROBUST` body weights) of
``J(t) = min_lambda |r(t)|^2 + ridge |lambda|^2``. ``J`` is continuously
differentiable (the ridge makes the optimum unique) and, by the envelope
theorem, its gradient is that of ``|r|^2 + ridge |lambda|^2`` with
``lambda`` held at the optimum: ``2 W r`` against the body's wrench and,
through the moment arms, against the planted points' horizontal positions
(the test compares it with central differences). In a frame with no foot
planted (a run's flight) the whole wrench is residual: the body's centre
of mass must fall freely.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.anthropometry import body_masses, standing_height
from ..core.com import FRICTION, GRAVITY, WINDOW
from ..core.nnls import RIDGE, friction_pyramid, nonnegative_least_squares
from ..core.skeleton import Skeleton

EDGES = 8
"""Edges of the friction pyramid the term uses (the measurement's 16 cost more and change little: cos(pi/8) = 92%)."""


BALANCE_RIDGE = 1e-4
"""The floor's least squares' ridge here (the measurement's is 1e-6): it spreads the load over the points a little
more, changes the cost by about 1e-6 of a body weight squared, and ends the least squares in two thirds of the steps."""
RATE = 30.0
"""Frames per second the term judges at most (a 120 fps motion every 4th frame): the body's momentum changes over
tenths of a second, and the floor's least squares is the term's cost."""
ROBUST = 0.1
"""Body weights of residual beyond which a frame's cost grows only linearly (pseudo-Huber): a frame no body could
perform (a run slowed to a quarter of its pace has flights without the time to fall) is not worth sliding the
planted feet for."""


def acceleration_kernel(fps: float, window: int = WINDOW, spacing: int = 1) -> np.ndarray:
    """The taps that give a path's smoothed second derivative at its middle frame.

    ``spacing`` 1: the ``window``-frame moving average, then a central
    second difference (7 taps for 5 frames). ``spacing`` s: the same on the
    path sampled every s frames (a ``window * s``-frame average, one less where that is even, differences
    s frames apart), so a 120 fps motion at spacing 4 is judged as at 30 fps.
    Exact for a quadratic path.
    """
    width = window * spacing - (1 - window * spacing % 2)  # odd: centred on a frame
    ma = np.full(width, 1.0 / width)
    diff = np.zeros(2 * spacing + 1)
    diff[[0, spacing, 2 * spacing]] = [1.0, -2.0, 1.0]
    return np.convolve(ma, diff) * (float(fps) / spacing) ** 2


@dataclass(frozen=True)
class Balance:
    """The balance term of one skeleton at one frame rate (see the module docstring).

    Attributes
    ----------
    names : tuple of str
        The points (:class:`~mocapdmp.core.kinematics.Pose` names) whose
        positions the term reads: the foot points first, then the mass elements' ends.
    feet : int
        How many of ``names`` are the foot points (their order: ``Baseline.points``).
    up : int
    horizontal : tuple of int
    floor : float
        The floor along ``up``, skeleton units.
    metres_per_unit, fps : float
    """

    names: tuple[str, ...]
    feet: int
    up: int
    horizontal: tuple[int, int]
    floor: float
    metres_per_unit: float
    fps: float
    starts: np.ndarray
    ends: np.ndarray
    fraction: np.ndarray
    mass: np.ndarray
    height: float
    mu: float = FRICTION
    edges: int = EDGES
    ridge: float = BALANCE_RIDGE
    robust: float = ROBUST

    @classmethod
    def of(cls, skeleton: Skeleton, points: tuple[str, ...], *, up: int, horizontal: tuple[int, int], floor: float,
           metres_per_unit: float, fps: float) -> Balance:  # fmt: skip
        """The term for ``skeleton``'s foot ``points`` (a 70 kg body: the masses cancel out of body weights)."""
        masses = body_masses(skeleton)
        names = list(points)
        for e in masses.elements:
            for n in (e.start, e.end):
                if n not in names:
                    names.append(n)
        index = {n: i for i, n in enumerate(names)}
        return cls(
            names=tuple(names), feet=len(points), up=up, horizontal=(int(horizontal[0]), int(horizontal[1])),
            floor=float(floor), metres_per_unit=float(metres_per_unit), fps=float(fps),
            starts=np.array([index[e.start] for e in masses.elements]),
            ends=np.array([index[e.end] for e in masses.elements]),
            fraction=np.array([e.com for e in masses.elements]), mass=np.array([e.mass for e in masses.elements]),
            height=standing_height(skeleton),
        )  # fmt: skip

    @property
    def stride(self) -> int:
        """Every how many frames the term looks (at most :data:`RATE` frames per second: 4 at 120 fps)."""
        return max(1, int(round(self.fps / RATE)))

    def judged(self, frames: int) -> np.ndarray:
        """The frames the term judges in a motion of ``frames`` frames: those with a full window, every
        :attr:`stride`."""
        h = len(acceleration_kernel(self.fps, spacing=self.stride)) // 2
        return np.arange(h, frames - h, self.stride)

    def unknowns(self, frames: int) -> tuple[int, int]:
        """The shape of the floor's ``lambda`` for a motion of ``frames`` frames: (:meth:`judged` frames,
        feet x edges)."""
        return len(self.judged(frames)), self.feet * self.edges

    def evaluate(
        self, positions: np.ndarray, planted: np.ndarray, lam: np.ndarray | None = None, start: np.ndarray | None = None
    ) -> BalanceValue:
        """The term at ``positions`` (T, len(names), 3), skeleton units, and its gradients.

        ``planted`` (T, feet): which foot points the floor may push in each
        frame. ``lam`` (:meth:`unknowns`): the floor's forces to use, for
        an optimiser that solves for them with the motion (the term's minimum
        over them is the module docstring's); without it they are solved
        for (non-negative least squares, from ``start``: a previous call's
        residuals, the same optimum sooner) and the gradient is the
        envelope theorem's. Fewer than 7 frames: no frame has a full window, the term is 0.
        """
        X = np.asarray(positions, dtype=np.float64)
        T = X.shape[0]
        kernel = acceleration_kernel(self.fps, spacing=self.stride)
        n = len(kernel)
        h = n // 2
        at_ = self.judged(T)
        Tv, cols = self.unknowns(T)
        if Tv == 0:
            return BalanceValue(0.0, np.zeros_like(X), np.zeros((0, 6)), np.zeros((0, cols)), np.zeros((0, cols)))
        mpu = self.metres_per_unit
        Q = X * mpu
        spread = self._spread(len(self.names))
        q = spread.T @ Q  # (T, E, 3): each mass at its centre
        acc = sum(kernel[j] * q[at_ + j - h] for j in range(n))  # (Tv, E, 3): the judged frames
        g = np.zeros(3)
        g[self.up] = -GRAVITY
        m = self.mass
        total = float(m.sum())
        weight = total * GRAVITY
        at = acc - g
        qc = q[at_]
        c = m @ qc / total
        arm = qc - c[:, None, :]
        F = m @ at
        M = m @ np.cross(arm, at)
        # the floor's wrench per unit lambda: each planted point's pyramid edges, in body weights
        edges = friction_pyramid(self.mu, self.edges, self.up, self.horizontal)
        s = Q[at_, : self.feet]
        s[..., self.up] = self.floor * mpu
        lever = s - c[:, None, :]  # (Tv, P, 3)
        on = np.asarray(planted, dtype=bool)[at_]
        P, Ne = self.feet, len(edges)
        Wf, Wm = 1.0 / weight, 1.0 / (weight * self.height)
        moment_cols = np.cross(lever[:, :, None, :], edges[None, None]) * weight  # (Tv, P, Ne, 3)
        A = np.concatenate([np.broadcast_to(edges[None, None] * weight * Wf, moment_cols.shape), moment_cols * Wm],
                           axis=-1)  # (Tv, P, Ne, 6)  # fmt: skip
        A = (A * on[:, :, None, None]).reshape(Tv, P * Ne, 6).transpose(0, 2, 1)  # (Tv, 6, P Ne)
        b = np.concatenate([F * Wf, M * Wm], axis=1)
        solved = lam is None
        if solved:
            lam = nonnegative_least_squares(A, b, self.ridge, start=start)
        lam = np.asarray(lam, dtype=np.float64).reshape(Tv, P * Ne)
        r = b - (A @ lam[..., None])[..., 0]
        J = np.sum(r * r, axis=1) + self.ridge * np.sum(lam * lam, axis=1)
        d2 = self.robust**2
        root = np.sqrt(1.0 + J / d2)
        value = float(np.mean(2.0 * d2 * (root - 1.0)))  # J where J is small, 2 delta sqrt(J) where it is large
        # the gradient, lambda held (at the optimum: the envelope theorem): per unit of F and of M
        scale = (1.0 / root / Tv)[:, None]
        phi = 2.0 * Wf * r[:, :3] * scale
        rho = 2.0 * Wm * r[:, 3:] * scale
        lam_grad = np.zeros_like(lam) if solved else scale * 2.0 * (self.ridge * lam - (r[:, None, :] @ A)[:, 0])
        forces = lam.reshape(Tv, P, Ne) @ edges * (weight * on[..., None])  # (Tv, P, 3), N
        g_at = m[None, :, None] * (phi[:, None, :] + np.cross(rho[:, None, :], arm))  # d/d (a_e - g)
        g_q = np.zeros_like(q)
        g_q[at_] += m[None, :, None] * np.cross(at, rho[:, None, :])
        g_c = np.cross(forces.sum(axis=1) - F, rho)  # (F_floor - F) x rho
        g_q[at_] += (m / total)[None, :, None] * g_c[:, None, :]
        for j in range(n):
            g_q[at_ + j - h] += kernel[j] * g_at  # the judged frames are apart: no index twice
        g_s = -np.cross(forces, rho[:, None, :])
        g_s[..., self.up] = 0.0  # the sole is on the floor, wherever the point is above it
        G = spread @ g_q
        G[at_, : self.feet] += g_s
        return BalanceValue(value, G * mpu, r, lam, lam_grad)

    def _spread(self, N: int) -> np.ndarray:
        """(N, E): how each point's position enters each mass's centre."""
        out = np.zeros((N, len(self.mass)))
        E = np.arange(len(self.mass))
        np.add.at(out, (self.starts, E), 1.0 - self.fraction)
        np.add.at(out, (self.ends, E), self.fraction)
        return out


@dataclass(frozen=True)
class BalanceValue:
    """:meth:`Balance.evaluate`'s result.

    Attributes
    ----------
    value : float
    grad : ndarray, shape (T, len(names), 3)
        Against the positions, skeleton units.
    residual : ndarray, shape (frames, 6)
        ``r`` per frame with a full window: force (body weights) then torque (body weight x height).
    lam, lam_grad : ndarray, shape :meth:`Balance.unknowns`
        The floor's forces used and the gradient against them (zero where they were solved for).
    """

    value: float
    grad: np.ndarray
    residual: np.ndarray
    lam: np.ndarray
    lam_grad: np.ndarray


__all__ = ["BALANCE_RIDGE", "Balance", "BalanceValue", "EDGES", "RATE", "ROBUST", "acceleration_kernel"]
