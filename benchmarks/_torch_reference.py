"""Straightforward torch DMP code the benchmarks compare the project's layer with.

Not part of the package: what a first version would write (a rollout as a
Python loop over frames, the closed-form weights solved anew at every
call), kept here so that the speed-ups in docs/benchmarks.md are measured
against something real.
"""

from __future__ import annotations

import numpy as np
import torch

from mocapdmp.dmp import rollout_operator, transition


def rollout_matrix(y0, yd0, g, f, *, dt, alpha, beta, tau=1.0):  # type: ignore[no-untyped-def]
    """The rollout as one matrix product over time (what the DMP layer does); shapes (B, C), (B, T, C)."""
    op = rollout_operator(f.shape[-2], dt, alpha, beta, tau)
    P, R = (torch.as_tensor(np.array(a), dtype=f.dtype) for a in (op.P, op.R))
    v = alpha * beta * g.unsqueeze(-2) + f
    T = f.shape[-2]
    cols = v.movedim(-2, 0).reshape(T, -1)
    rv = (R @ cols).reshape((T,) + tuple(v.shape[:-2]) + (v.shape[-1],)).movedim(0, -2)
    return P[:, 0, None] * y0.unsqueeze(-2) + P[:, 1, None] * yd0.unsqueeze(-2) + rv


def rollout_loop(y0, yd0, g, f, *, dt, alpha, beta, tau=1.0):  # type: ignore[no-untyped-def]
    """The same rollout, one frame at a time."""
    tr = transition(alpha, beta, tau, dt)
    (a00, a01), (a10, a11) = tr.A.tolist()
    b0, b1 = tr.b0.tolist(), tr.b1.tolist()
    v = alpha * beta * g.unsqueeze(-2) + f
    pos, vel = y0.expand_as(v[..., 0, :]), yd0.expand_as(v[..., 0, :])
    out = [pos]
    for k in range(f.shape[-2] - 1):
        vk, vk1 = v[..., k, :], v[..., k + 1, :]
        pos, vel = a00 * pos + a01 * vel + b0[0] * vk + b1[0] * vk1, a10 * pos + a11 * vel + b0[1] * vk + b1[1] * vk1
        out.append(pos)
    return torch.stack(out, dim=-2)


def fit_weights(z, basis, *, dt, alpha, beta, tau=1.0, regularization=1e-6):  # type: ignore[no-untyped-def]
    """Closed-form forcing weights of demonstrations ``z`` (D, T, K) in trajectory space, solved at every call."""
    D, T, K = z.shape
    op = rollout_operator(T, dt, alpha, beta, tau)
    P, R = (torch.as_tensor(np.array(a), dtype=z.dtype) for a in (op.P, op.R))
    (zd,) = torch.gradient(z, spacing=dt, dim=1, edge_order=2)
    free = P[:, 0, None] * z[:, :1] + P[:, 1, None] * zd[:, :1] + (R.sum(1) * alpha * beta)[:, None] * z[:, -1:]
    X = (R @ basis).repeat(D, 1)
    G = X.T @ X
    lam = regularization * torch.diagonal(G).mean()
    return torch.linalg.solve(G + lam * torch.eye(G.shape[0], dtype=z.dtype), X.T @ (z - free).reshape(D * T, K))
