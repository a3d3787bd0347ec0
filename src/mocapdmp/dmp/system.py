"""The transformation system and its exact discretisation.

The system ``tau^2 ydd = alpha (beta (g - y) - tau yd) + f`` is linear and
time-invariant for fixed ``alpha``, ``beta``, ``tau`` and step ``dt``. With
the input ``v = alpha beta g + f`` held piecewise linear between frames
(first-order hold), one step from frame ``k`` to ``k + 1`` is exactly::

    x_{k+1} = A x_k + b0 v_k + b1 v_{k+1},      x = (y, yd)

(computed once from a matrix exponential, so there is no integration error
and no step-size limit). Unrolled over ``T`` frames a whole rollout is a
linear map of the start state and the inputs::

    y = P[:, 0] y0 + P[:, 1] yd0 + R v,         R lower-triangular (T, T)

which :func:`rollout_matrix` evaluates as one matrix product instead of a
loop over frames; :func:`rollout_loop` is the step-by-step reference.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.linalg import expm

from ..core.errors import ConfigError


@dataclass(frozen=True)
class Transition:
    """One exact step of the transformation system.

    Attributes
    ----------
    A : ndarray, shape (2, 2)
        State transition of ``(y, yd)``.
    b0, b1 : ndarray, shape (2,)
        Weights of the input ``v`` at the start and at the end of the step.
    """

    A: np.ndarray
    b0: np.ndarray
    b1: np.ndarray


def check_gains(alpha: float, beta: float, tau: float, dt: float) -> None:
    for name, value in (("alpha", alpha), ("beta", beta), ("tau", tau), ("dt", dt)):
        if not np.isfinite(value) or value <= 0:
            raise ConfigError(f"{name} must be a positive number, got {value!r}")


@lru_cache(maxsize=256)
def transition(alpha: float, beta: float, tau: float, dt: float) -> Transition:
    """The exact first-order-hold step of the system for one ``dt``."""
    check_gains(alpha, beta, tau, dt)
    M = np.array([[0.0, 1.0], [-alpha * beta / tau**2, -alpha / tau]])
    n = np.array([0.0, 1.0 / tau**2])
    # augmented system in normalised time sigma = t / dt: x' = M dt x + n dt u, u' = du, du' = 0
    aug = np.zeros((4, 4))
    aug[:2, :2] = M * dt
    aug[:2, 2] = n * dt
    aug[2, 3] = 1.0
    E = expm(aug)
    A, g0, g1 = E[:2, :2], E[:2, 2], E[:2, 3]
    for arr in (A, g0, g1):
        arr.flags.writeable = False
    b0 = (g0 - g1).copy()
    b1 = g1.copy()
    b0.flags.writeable = False
    b1.flags.writeable = False
    return Transition(A=A, b0=b0, b1=b1)


@dataclass(frozen=True)
class RolloutOperator:
    """The rollout as a linear map, for ``n_steps`` frames.

    Attributes
    ----------
    P : ndarray, shape (n_steps, 2)
        Position response to the start state ``(y0, yd0)``.
    R : ndarray, shape (n_steps, n_steps)
        Position response to the input ``v`` (lower triangular, row 0 is zero).
    Pd, Rd : ndarray
        The same for the velocity.
    """

    P: np.ndarray
    R: np.ndarray
    Pd: np.ndarray
    Rd: np.ndarray


def _lower_toeplitz(c: np.ndarray) -> np.ndarray:
    """``M[k, j] = c[k - j]`` for ``k >= j``, else 0: array, shape (T, T), from ``c`` (T,)."""
    T = c.shape[0]
    padded = np.concatenate([np.zeros(T - 1), c])  # padded[T - 1 + m] = c[m], zero for m < 0
    return np.lib.stride_tricks.sliding_window_view(padded, T)[:, ::-1].copy()  # [k, j] = padded[k + T - 1 - j]


@lru_cache(maxsize=64)
def rollout_operator(n_steps: int, dt: float, alpha: float, beta: float, tau: float) -> RolloutOperator:
    """Build (and cache) the matrices of :class:`RolloutOperator`.

    Because the system is time-invariant, row ``k`` of ``R`` is the impulse
    response shifted: ``R[k, j] = h[k - j]`` with a first-order-hold
    correction, so the whole operator costs ``O(n_steps^2)`` to fill.
    """
    if n_steps < 1:
        raise ConfigError(f"a rollout needs at least one frame, got {n_steps}")
    tr = transition(alpha, beta, tau, dt)
    T = int(n_steps)
    # powers A^k x for the start state and for the two input weights
    powers = np.empty((T, 2, 2))
    powers[0] = np.eye(2)
    for k in range(1, T):
        powers[k] = tr.A @ powers[k - 1]
    P = powers[:, :, :]  # state after k steps from x0: A^k
    # response to a unit input v_j: enters step j (as b0) and step j-1 (as b1)
    # state after k steps: sum_{i<k} A^{k-1-i} (b0 v_i + b1 v_{i+1})
    # => coefficient of v_j: A^{k-1-j} b0 (j <= k-1) + A^{k-j} b1 (1 <= j <= k)
    hb0 = np.einsum("kab,b->ka", powers, tr.b0)  # A^m b0, m = 0..T-1
    hb1 = np.einsum("kab,b->ka", powers, tr.b1)
    # R[k, j] = c0[k - j] + c1[k - j] (the latter for j >= 1) below the diagonal, zero above, one
    # Toeplitz matrix each: c0[m] = A^(m-1) b0 (c0[0] = 0), c1[m] = A^m b1; row 0 is zero (c0[0] = 0,
    # and the column j = 0 has no b1 term)
    c0 = np.concatenate([np.zeros((1, 2)), hb0[:-1]])
    R = []
    for d in range(2):
        R_d = _lower_toeplitz(c0[:, d])
        R_d[:, 1:] += _lower_toeplitz(hb1[:, d])[:, 1:]
        R.append(R_d)
    out = RolloutOperator(
        P=np.ascontiguousarray(P[:, 0, :]),
        R=R[0],
        Pd=np.ascontiguousarray(P[:, 1, :]),
        Rd=R[1],
    )
    for arr in (out.P, out.R, out.Pd, out.Rd):
        arr.flags.writeable = False
    return out


def drive(goal: np.ndarray, force: np.ndarray, alpha: float, beta: float) -> np.ndarray:
    """The system input ``v = alpha beta g + f``.

    Parameters
    ----------
    goal : array, shape (..., C) or (..., T, C)
        A constant goal, or one per frame (a goal that moves, as in blending).
    force : array, shape (..., T, C)
    """
    goal = np.asarray(goal, dtype=np.float64)
    if goal.ndim == force.ndim - 1:
        goal = goal[..., None, :]
    return alpha * beta * goal + force


def apply_in_time(M: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``M @ x`` along the time axis of ``x`` (..., T, C), as one matrix product.

    Folding every batch dimension and channel into the columns of a single
    (T, T) x (T, B*C) product is much faster than a batched product of small
    (T, T) x (T, C) blocks.
    """
    T = x.shape[-2]
    cols = np.moveaxis(x, -2, 0).reshape(T, -1)
    return np.moveaxis((M @ cols).reshape((M.shape[0],) + x.shape[:-2] + x.shape[-1:]), 0, -2)


def rollout_matrix(
    y0: np.ndarray,
    yd0: np.ndarray,
    goal: np.ndarray,
    force: np.ndarray,
    *,
    dt: float,
    alpha: float,
    beta: float,
    tau: float = 1.0,
    velocity: bool = False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Roll the system out over ``T = force.shape[-2]`` frames as one matrix product.

    Parameters
    ----------
    y0, yd0 : array, shape (..., C)
        Start position and velocity (frame 0).
    goal : array, shape (..., C) or (..., T, C)
    force : array, shape (..., T, C)
        The forcing term at every frame.

    Returns
    -------
    y : array, shape (..., T, C)
        Positions; ``y[..., 0, :] == y0``. With ``velocity``, also ``yd``.
    """
    force = np.asarray(force, dtype=np.float64)
    T = force.shape[-2]
    op = rollout_operator(T, float(dt), float(alpha), float(beta), float(tau))
    v = drive(goal, force, alpha, beta)
    y0 = np.asarray(y0, dtype=np.float64)[..., None, :]
    yd0 = np.asarray(yd0, dtype=np.float64)[..., None, :]
    y = op.P[:, 0, None] * y0 + op.P[:, 1, None] * yd0 + apply_in_time(op.R, v)
    if not velocity:
        return y
    yd = op.Pd[:, 0, None] * y0 + op.Pd[:, 1, None] * yd0 + apply_in_time(op.Rd, v)
    return y, yd


def rollout_loop(
    y0: np.ndarray,
    yd0: np.ndarray,
    goal: np.ndarray,
    force: np.ndarray,
    *,
    dt: float,
    alpha: float,
    beta: float,
    tau: float = 1.0,
    velocity: bool = False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """The same rollout as :func:`rollout_matrix`, one step per frame (the reference)."""
    force = np.asarray(force, dtype=np.float64)
    tr = transition(float(alpha), float(beta), float(tau), float(dt))
    v = drive(goal, force, alpha, beta)
    T = force.shape[-2]
    y = np.empty(force.shape)
    yd = np.empty(force.shape)
    pos = np.broadcast_to(np.asarray(y0, dtype=np.float64), force[..., 0, :].shape).copy()
    vel = np.broadcast_to(np.asarray(yd0, dtype=np.float64), force[..., 0, :].shape).copy()
    y[..., 0, :] = pos
    yd[..., 0, :] = vel
    A, b0, b1 = tr.A, tr.b0, tr.b1
    for k in range(T - 1):
        pos, vel = (
            A[0, 0] * pos + A[0, 1] * vel + b0[0] * v[..., k, :] + b1[0] * v[..., k + 1, :],
            A[1, 0] * pos + A[1, 1] * vel + b0[1] * v[..., k, :] + b1[1] * v[..., k + 1, :],
        )
        y[..., k + 1, :] = pos
        yd[..., k + 1, :] = vel
    return (y, yd) if velocity else y


def rollout_varying(
    y0: np.ndarray,
    yd0: np.ndarray,
    goal: np.ndarray,
    force: np.ndarray,
    taus: np.ndarray,
    *,
    dt: float,
    alpha: float,
    beta: float,
) -> np.ndarray:
    """A rollout whose temporal scaling changes over time (blending movements of different speeds).

    Step ``k -> k + 1`` uses the exact transition for the mean of ``taus[k]``
    and ``taus[k + 1]``; with a constant ``tau`` this is :func:`rollout_loop`.

    Parameters
    ----------
    y0, yd0 : array, shape (C,)
    goal, force : array, shape (T, C)
    taus : array, shape (T,)
    """
    force = np.asarray(force, dtype=np.float64)
    goal = np.broadcast_to(np.asarray(goal, dtype=np.float64), force.shape)
    taus = np.asarray(taus, dtype=np.float64)
    T = force.shape[0]
    y = np.empty(force.shape)
    pos, vel = np.array(y0, dtype=np.float64), np.array(yd0, dtype=np.float64)
    y[0] = pos
    v = alpha * beta * goal + force
    for k in range(T - 1):
        tau = float(0.5 * (taus[k] + taus[k + 1]))
        tr = transition(float(alpha), float(beta), round(tau, 12), float(dt))
        a, b0, b1 = tr.A, tr.b0, tr.b1
        pos, vel = (
            a[0, 0] * pos + a[0, 1] * vel + b0[0] * v[k] + b1[0] * v[k + 1],
            a[1, 0] * pos + a[1, 1] * vel + b0[1] * v[k] + b1[1] * v[k + 1],
        )
        y[k + 1] = pos
    return y
