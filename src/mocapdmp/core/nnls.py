"""Forces a floor can give: the friction pyramid and the batched non-negative least squares that fits them.

The inverse dynamics (:mod:`mocapdmp.dynamics.inverse`) fit the floor's
forces to what a measured motion needs; the constraints' balance term
(:mod:`mocapdmp.models.balance`) fits them to what a motion being made needs.
Both solve many small problems at once (one per frame), in numpy.
"""

from __future__ import annotations

import numpy as np

RIDGE = 1e-6
"""The default ridge: it spreads a load over the points that could each carry it."""


def friction_pyramid(mu: float, edges: int, up: int = 2, horizontal: tuple[int, int] = (0, 1)) -> np.ndarray:
    """Edge directions (edges, 3) of the friction pyramid about the ``up`` axis, inscribed in the cone
    ``|f_h| <= mu f_up``."""
    theta = 2 * np.pi * np.arange(edges) / edges
    out = np.zeros((edges, 3))
    out[:, horizontal[0]] = mu * np.cos(theta)
    out[:, horizontal[1]] = mu * np.sin(theta)
    out[:, up] = 1.0
    return out


def nonnegative_least_squares(
    A: np.ndarray, b: np.ndarray, ridge: float = RIDGE, *, start: np.ndarray | None = None
) -> np.ndarray:
    """``argmin |A x - b|^2 + ridge |x|^2`` over ``x >= 0`` (``ridge > 0``) for a batch of problems, through their duals.

    Parameters
    ----------
    A : ndarray, shape (F, k, n)
    b : ndarray, shape (F, k)
    start : ndarray, shape (F, k), optional
        Residuals ``b - A x`` to start from (a nearby problem's: an
        optimiser's previous step); default ``b``. The dual is strictly
        convex: the optimum is the same from anywhere, in fewer steps from nearby.

    Returns
    -------
    ndarray, shape (F, n)

    With ``r = b - A x`` the optimum satisfies ``x = max(A^T r, 0) / ridge``,
    and ``r`` minimises the strictly convex, piecewise quadratic
    ``|r|^2 / 2 - b.r + |max(A^T r, 0)|^2 / (2 ridge)`` over ``k`` unknowns
    (here 6): Newton's method with an exact line search finds it in a few
    steps, however many columns (contact points times pyramid edges) there
    are, all problems at once. The tests compare it with
    ``scipy.optimize.nnls`` (importing ``scipy.optimize`` costs a second at start-up).
    """
    if ridge <= 0:
        raise ValueError("the ridge must be positive")
    A = np.asarray(A, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    F, k, n = A.shape
    r = b.copy() if start is None or np.shape(start) != b.shape else np.array(start, dtype=np.float64)
    busy = np.ones(F, dtype=bool)
    previous = np.zeros((F, n), dtype=bool)
    eye = np.eye(k)
    for it in range(100):
        idx = np.flatnonzero(busy)
        if not idx.size:
            break
        Ab, rb = A[idx], r[idx]
        y = (rb[:, None, :] @ Ab)[:, 0]
        on = y > 0
        grad = rb - b[idx] + (Ab @ np.where(on, y, 0.0)[..., None])[..., 0] / ridge
        Aon = Ab * on[:, None, :]
        step = -np.linalg.solve(eye + (Aon @ Ab.transpose(0, 2, 1)) / ridge, grad[..., None])[..., 0]
        still = (np.all(on == previous[idx], axis=1) if it else np.zeros(idx.size, dtype=bool)) & (
            np.abs(step).max(axis=1) <= 1e-12 * (1 + np.abs(rb).max(axis=1))
        )
        previous[idx] = on
        t = _exact_steps(Ab, b[idx], rb, step, ridge)
        r[idx] = new = rb + t[:, None] * step
        # a full Newton step that stays where the same columns are on is the optimum (the dual is that quadratic there)
        exact = (np.abs(t - 1.0) <= 1e-9) & np.all(((new[:, None, :] @ Ab)[:, 0] > 0) == on, axis=1)
        busy[idx[still | exact | (t <= 0)]] = False
    return np.maximum((r[:, None, :] @ A)[:, 0], 0.0) / ridge


def _exact_steps(A: np.ndarray, b: np.ndarray, r: np.ndarray, d: np.ndarray, ridge: float) -> np.ndarray:
    """Per problem, the step ``t >= 0`` that minimises the dual along ``r + t d``.

    Along the line the dual's slope is ``c0 + c1 t + sum_j q_j max(p_j + t q_j, 0) / ridge``:
    piecewise linear and increasing, with a knot where a ``p_j + t q_j``
    changes sign. Sorting the knots and summing what each one switches on
    or off gives every piece's line; the step is the root on the first
    piece whose right end has a slope >= 0.
    """
    p = (r[:, None, :] @ A)[:, 0]
    q = (d[:, None, :] @ A)[:, 0]
    c0 = np.einsum("fk,fk->f", d, r) - np.einsum("fk,fk->f", b, d)
    c1 = np.einsum("fk,fk->f", d, d)
    on0 = (p > 0) | ((p == 0) & (q > 0))
    a0 = c0 + np.where(on0, q * p, 0.0).sum(axis=1) / ridge
    b0 = c1 + np.where(on0, q * q, 0.0).sum(axis=1) / ridge
    with np.errstate(divide="ignore", invalid="ignore"):
        knots = -p / q
    switches = ((p > 0) & (q < 0)) | ((p < 0) & (q > 0))
    knots = np.where(switches & np.isfinite(knots), knots, np.inf)
    order = np.argsort(knots, axis=1)
    knots = np.take_along_axis(knots, order, axis=1)
    sign = np.take_along_axis(np.where(q > 0, 1.0, -1.0), order, axis=1)  # q > 0: the piece turns on
    qs, ps = np.take_along_axis(q, order, axis=1), np.take_along_axis(p, order, axis=1)
    da = np.where(np.isfinite(knots), sign * qs * ps / ridge, 0.0)
    db = np.where(np.isfinite(knots), sign * qs * qs / ridge, 0.0)
    a = np.concatenate([a0[:, None], a0[:, None] + np.cumsum(da, axis=1)], axis=1)  # (F, n + 1): each piece's line
    bb = np.concatenate([b0[:, None], b0[:, None] + np.cumsum(db, axis=1)], axis=1)
    right = np.concatenate([knots, np.full((len(p), 1), np.inf)], axis=1)
    with np.errstate(invalid="ignore"):
        at_right = np.where(np.isfinite(right), a + bb * np.where(np.isfinite(right), right, 0.0), np.inf)
    first = np.argmax(at_right >= 0, axis=1)
    rows = np.arange(len(p))
    a_f, b_f = a[rows, first], bb[rows, first]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(b_f > 0, -a_f / b_f, 0.0)
    return np.maximum(np.nan_to_num(t, nan=0.0, posinf=0.0, neginf=0.0), 0.0)


__all__ = ["RIDGE", "friction_pyramid", "nonnegative_least_squares"]
