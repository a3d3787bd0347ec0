"""Learning the forcing term from demonstrations.

The target force of a demonstration ``y`` (derivatives by central
differences at its frame rate, ``g`` its last frame for a discrete DMP)::

    f_target = tau^2 ydd - alpha (beta (g - y) - tau yd)

Fit methods (:data:`FITS`), all vectorised over channels and over several
demonstrations that share one set of weights:

``rollout`` (default)
    Ridge regression in trajectory space: the weights that make the
    rollout from each demonstration's start state closest to it. The
    rollout is linear in the weights (see :mod:`mocapdmp.dmp.system`), so
    this is one linear solve, and it minimises what evaluation measures.
``ridge``
    Global regularised least squares of ``f_target`` on all bases at once.
``lwr``
    Locally weighted regression, one basis at a time (as in the research).

Regularisation is relative: ``lambda * trace(X^T X) / N`` is added to the
normal equations, so it does not depend on the data's units.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..core.errors import ConfigError, UnknownNameError
from .system import drive, rollout_operator

DEFAULT_REGULARIZATION = 1e-6


def derivatives(y: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Velocity and acceleration by central differences (second order at the ends).

    Parameters
    ----------
    y : array, shape (..., T, C), T >= 3

    Returns
    -------
    yd, ydd : arrays, shape (..., T, C)
    """
    y = np.asarray(y, dtype=np.float64)
    if y.shape[-2] < 3:
        raise ConfigError(f"a demonstration needs at least 3 frames, got {y.shape[-2]}")
    yd = np.gradient(y, dt, axis=-2, edge_order=2)
    ydd = np.gradient(yd, dt, axis=-2, edge_order=2)
    return yd, ydd


def target_force(
    y: np.ndarray,
    dt: float,
    *,
    alpha: float,
    beta: float,
    tau: float = 1.0,
    goal: np.ndarray | None = None,
) -> np.ndarray:
    """The forcing term that makes the system follow ``y``, shape (..., T, C).

    ``goal`` (shape (..., C)) defaults to the last frame.
    """
    yd, ydd = derivatives(y, dt)
    g = y[..., -1, :] if goal is None else np.asarray(goal, dtype=np.float64)
    return tau**2 * ydd - alpha * (beta * (g[..., None, :] - y) - tau * yd)


def ridge_solve(X: np.ndarray, Y: np.ndarray, regularization: float) -> np.ndarray:
    """Solve ``min |X W - Y|^2 + lam |W|^2`` with relative ``lam``.

    Parameters
    ----------
    X : array, shape (..., M, N)
    Y : array, shape (..., M, K)

    Returns
    -------
    W : array, shape (..., N, K)
    """
    G = np.swapaxes(X, -1, -2) @ X
    n = G.shape[-1]
    scale = np.trace(G, axis1=-2, axis2=-1) / n
    lam = float(regularization) * np.where(scale > 0, scale, 1.0)
    G = G + lam[..., None, None] * np.eye(n)
    return np.linalg.solve(G, np.swapaxes(X, -1, -2) @ Y)


@dataclass(frozen=True)
class FitProblem:
    """Everything a fit method needs, for D demonstrations of T frames and C channels.

    Attributes
    ----------
    y : (D, T, C)         the demonstrations
    goal : (D, C)         each one's goal (discrete: its last frame; rhythmic: its anchor)
    basis : (T, N)        normalised basis activations at each frame
    psi : (T, N)          the same, not normalised (for LWR)
    xi : (D, T, C) or None  the forcing term's scaling (``s (g - y0)``), None if unscaled
    dt, alpha, beta, tau  the system
    """

    y: np.ndarray
    goal: np.ndarray
    basis: np.ndarray
    psi: np.ndarray
    xi: np.ndarray | None
    dt: float
    alpha: float
    beta: float
    tau: float


def _force(p: FitProblem) -> np.ndarray:
    return target_force(p.y, p.dt, alpha=p.alpha, beta=p.beta, tau=p.tau, goal=p.goal)


def _stack(a: np.ndarray) -> np.ndarray:
    """(D, T, K) -> (D*T, K)."""
    return a.reshape(-1, a.shape[-1])


def fit_ridge(p: FitProblem, regularization: float = DEFAULT_REGULARIZATION) -> np.ndarray:
    """Weights (N, C) by ridge regression of the target force on all bases."""
    f = _force(p)
    D = p.y.shape[0]
    if p.xi is None:
        X = np.concatenate([p.basis] * D, axis=0)
        return ridge_solve(X, _stack(f), regularization)
    # a design per channel: basis scaled by that channel's xi
    X = np.concatenate([p.basis[None, :, :, None] * p.xi[:, :, None, :]], axis=0)  # (D, T, N, C)
    X = np.moveaxis(X, -1, 0).reshape(p.y.shape[-1], -1, p.basis.shape[1])  # (C, D*T, N)
    F = np.moveaxis(f, -1, 0).reshape(p.y.shape[-1], -1, 1)  # (C, D*T, 1)
    return ridge_solve(X, F, regularization)[..., 0].T


def fit_lwr(p: FitProblem, regularization: float = DEFAULT_REGULARIZATION) -> np.ndarray:
    """Weights (N, C) by locally weighted regression, one basis at a time."""
    f = _force(p)
    xi = np.ones_like(f) if p.xi is None else p.xi
    num = np.einsum("tn,dtc->nc", p.psi, xi * f)
    den = np.einsum("tn,dtc->nc", p.psi, xi * xi)
    return num / (den + 1e-12 * max(float(den.max()), 1e-300))


def fit_rollout(p: FitProblem, regularization: float = DEFAULT_REGULARIZATION) -> np.ndarray:
    """Weights (N, C) that bring each demonstration's rollout closest to it."""
    D, T, C = p.y.shape
    op = rollout_operator(T, p.dt, p.alpha, p.beta, p.tau)
    yd0 = np.gradient(p.y, p.dt, axis=-2, edge_order=2)[:, 0, :]
    y0 = p.y[:, 0, :]
    free = op.P[:, 0, None] * y0[:, None, :] + op.P[:, 1, None] * yd0[:, None, :]
    free = free + op.R @ drive(p.goal, np.zeros_like(p.y), p.alpha, p.beta)
    residual = p.y - free  # (D, T, C): what the forcing term has to add
    if p.xi is None:
        A = op.R @ p.basis  # (T, N)
        X = np.concatenate([A] * D, axis=0)
        return ridge_solve(X, _stack(residual), regularization)
    Xc = op.R @ (p.basis[None, :, :, None] * p.xi[:, :, None, :]).transpose(3, 0, 1, 2)  # (C, D, T, N)
    Xc = Xc.reshape(C, D * T, -1)
    Rc = np.moveaxis(residual, -1, 0).reshape(C, D * T, 1)
    return ridge_solve(Xc, Rc, regularization)[..., 0].T


FITS: dict[str, Callable[[FitProblem, float], np.ndarray]] = {
    "rollout": fit_rollout,
    "ridge": fit_ridge,
    "lwr": fit_lwr,
}


def fit_weights(method: str, problem: FitProblem, regularization: float = DEFAULT_REGULARIZATION) -> np.ndarray:
    """Weights (N, C) by a method of :data:`FITS`."""
    try:
        fit = FITS[method]
    except KeyError:
        raise UnknownNameError("fit method", method, FITS) from None
    if regularization < 0:
        raise ConfigError(f"regularization must be >= 0, got {regularization!r}")
    return fit(problem, regularization)
