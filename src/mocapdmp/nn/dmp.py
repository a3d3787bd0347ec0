"""The DMP in torch: batched, differentiable, float32 or float64, CPU or CUDA.

Numerically the same as :mod:`mocapdmp.dmp` (tested): the rollout operator
matrices come from the numpy reference, built once per length and cached
per dtype and device, so a rollout of a whole batch is one matrix product.
Shapes: ``(B, T, C)`` (sequences, frames, channels).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import torch

from ..core.errors import UnknownNameError
from ..dmp import system as npsys
from ..dmp.fit import DEFAULT_REGULARIZATION, FITS


@lru_cache(maxsize=64)
def _operator(n_steps: int, dt: float, alpha: float, beta: float, tau: float, dtype: torch.dtype, device: str):
    op = npsys.rollout_operator(n_steps, dt, alpha, beta, tau)
    return tuple(torch.as_tensor(np.array(a), dtype=dtype, device=device) for a in (op.P, op.R, op.Pd, op.Rd))


def operator(n_steps: int, dt: float, alpha: float, beta: float, tau: float = 1.0, *,
             dtype: torch.dtype = torch.float32, device: torch.device | str = "cpu"):  # fmt: skip
    """``(P, R, Pd, Rd)`` tensors of :func:`mocapdmp.dmp.rollout_operator`."""
    return _operator(int(n_steps), float(dt), float(alpha), float(beta), float(tau), dtype, str(torch.device(device)))


def drive(goal: torch.Tensor, force: torch.Tensor, alpha: float, beta: float) -> torch.Tensor:
    """``v = alpha beta g + f``; ``goal`` (..., C) constant or (..., T, C) per frame."""
    if goal.dim() == force.dim() - 1:
        goal = goal.unsqueeze(-2)
    return alpha * beta * goal + force


def apply_in_time(M: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
    """``M @ x`` along the time axis of ``x`` (..., T, C) as one (T, T) x (T, B*C) product."""
    T = x.shape[-2]
    cols = x.movedim(-2, 0).reshape(T, -1)
    return (M @ cols).reshape((M.shape[0],) + tuple(x.shape[:-2]) + (x.shape[-1],)).movedim(0, -2)


def rollout_matrix(
    y0: torch.Tensor,
    yd0: torch.Tensor,
    goal: torch.Tensor,
    force: torch.Tensor,
    *,
    dt: float,
    alpha: float,
    beta: float,
    tau: float = 1.0,
    velocity: bool = False,
) -> torch.Tensor | tuple[torch.Tensor, torch.Tensor]:
    """The rollout as one matrix product; see :func:`mocapdmp.dmp.rollout_matrix`.

    Parameters
    ----------
    y0, yd0 : tensor, shape (..., C)
    goal : tensor, shape (..., C) or (..., T, C)
    force : tensor, shape (..., T, C)

    Returns
    -------
    tensor, shape (..., T, C) (and the velocity with ``velocity``)
    """
    T = force.shape[-2]
    P, R, Pd, Rd = operator(T, dt, alpha, beta, tau, dtype=force.dtype, device=force.device)
    v = drive(goal, force, alpha, beta)
    y = P[:, 0, None] * y0.unsqueeze(-2) + P[:, 1, None] * yd0.unsqueeze(-2) + apply_in_time(R, v)
    if not velocity:
        return y
    yd = Pd[:, 0, None] * y0.unsqueeze(-2) + Pd[:, 1, None] * yd0.unsqueeze(-2) + apply_in_time(Rd, v)
    return y, yd


def rollout_loop(
    y0: torch.Tensor,
    yd0: torch.Tensor,
    goal: torch.Tensor,
    force: torch.Tensor,
    *,
    dt: float,
    alpha: float,
    beta: float,
    tau: float = 1.0,
) -> torch.Tensor:
    """The same rollout one frame at a time (the straightforward implementation)."""
    tr = npsys.transition(float(alpha), float(beta), float(tau), float(dt))
    A = [[float(tr.A[i, j]) for j in range(2)] for i in range(2)]
    b0 = [float(x) for x in tr.b0]
    b1 = [float(x) for x in tr.b1]
    v = drive(goal, force, alpha, beta)
    pos = y0.expand_as(v[..., 0, :])
    vel = yd0.expand_as(v[..., 0, :])
    out = [pos]
    for k in range(force.shape[-2] - 1):
        vk, vk1 = v[..., k, :], v[..., k + 1, :]
        pos, vel = (
            A[0][0] * pos + A[0][1] * vel + b0[0] * vk + b1[0] * vk1,
            A[1][0] * pos + A[1][1] * vel + b0[1] * vk + b1[1] * vk1,
        )
        out.append(pos)
    return torch.stack(out, dim=-2)


def derivatives(y: torch.Tensor, dt: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Central differences, second order at the ends (as :func:`numpy.gradient`)."""
    (yd,) = torch.gradient(y, spacing=dt, dim=-2, edge_order=2)
    (ydd,) = torch.gradient(yd, spacing=dt, dim=-2, edge_order=2)
    return yd, ydd


def target_force(
    y: torch.Tensor, dt: float, *, alpha: float, beta: float, tau: float = 1.0, goal: torch.Tensor | None = None
) -> torch.Tensor:
    """``tau^2 ydd - alpha (beta (g - y) - tau yd)``, shape (..., T, C); ``goal`` defaults to the last frame."""
    yd, ydd = derivatives(y, dt)
    g = y[..., -1, :] if goal is None else goal
    return tau**2 * ydd - alpha * (beta * (g.unsqueeze(-2) - y) - tau * yd)


def ridge_solve(X: torch.Tensor, Y: torch.Tensor, regularization: float = DEFAULT_REGULARIZATION) -> torch.Tensor:
    """``argmin |X W - Y|^2 + lam |W|^2`` with relative ``lam``; differentiable.

    X : (..., M, N), Y : (..., M, K) -> W : (..., N, K)
    """
    Xt = X.transpose(-1, -2)
    G = Xt @ X
    n = G.shape[-1]
    scale = torch.diagonal(G, dim1=-2, dim2=-1).sum(-1) / n
    lam = regularization * torch.where(scale > 0, scale, torch.ones_like(scale))
    eye = torch.eye(n, dtype=X.dtype, device=X.device)
    return torch.linalg.solve(G + lam[..., None, None] * eye, Xt @ Y)


def fit_weights(
    method: str,
    y: torch.Tensor,
    basis: torch.Tensor,
    *,
    dt: float,
    alpha: float,
    beta: float,
    tau: float = 1.0,
    goal: torch.Tensor | None = None,
    psi: torch.Tensor | None = None,
    regularization: float = DEFAULT_REGULARIZATION,
) -> torch.Tensor:
    """Closed-form forcing weights for demonstrations ``y`` (D, T, C); returns (N, C).

    The unscaled forcing term, methods ``rollout``, ``ridge`` and ``lwr`` as
    in :mod:`mocapdmp.dmp.fit`. Gradients flow through the solve, so a layer
    can fit its DMP inside the forward pass.
    """
    D, T, C = y.shape
    g = y[:, -1, :] if goal is None else goal
    if method == "rollout":
        P, R, _, _ = operator(T, dt, alpha, beta, tau, dtype=y.dtype, device=y.device)
        (yd,) = torch.gradient(y, spacing=dt, dim=-2, edge_order=2)
        free = P[:, 0, None] * y[:, :1, :] + P[:, 1, None] * yd[:, :1, :] + R @ drive(g, torch.zeros_like(y), alpha, beta)
        residual = (y - free).reshape(D * T, C)
        X = (R @ basis).repeat(D, 1)
        return ridge_solve(X, residual, regularization)
    f = target_force(y, dt, alpha=alpha, beta=beta, tau=tau, goal=g)
    if method == "ridge":
        return ridge_solve(basis.repeat(D, 1), f.reshape(D * T, C), regularization)
    if method == "lwr":
        if psi is None:
            raise ValueError("lwr needs the unnormalised basis psi")
        num = torch.einsum("tn,dtc->nc", psi, f)
        den = psi.sum(0)[:, None] * D
        return num / den
    raise UnknownNameError("fit method", method, FITS)
