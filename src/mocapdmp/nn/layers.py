"""The DMP as a layer over latent trajectories.

:class:`LatentDMP` holds one movement's DMP for ``D`` demonstrations of
``T`` frames in a ``K``-dimensional latent space. Its forward pass returns
what the DMP makes of the latent trajectories:

``rollout`` (free rollout)
    The rollout from each demonstration's own start state (first latent
    frame and its velocity) towards its goal (last frame; the mean for a
    rhythmic DMP), exactly what generation later produces.
``one-step``
    The research's layer (its equations 3.26-3.30): each frame predicted
    from the demonstration's own previous latent state,
    ``z~_t = A1 z_{t-1} + B1 zd_{t-1} + C1 g + D1 f_t``, here with the exact
    first-order-hold coefficients of :mod:`mocapdmp.dmp.system`.

The forcing weights are either solved in closed form inside the forward
pass (differentiable ridge regression, ``closed-form``) or learned as
parameters (``learned``, the research's). Because the basis, the rollout
operator and the regularised normal matrix are constant, the closed form
is precomputed: a step costs a few small matrix products.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from ..core.errors import UnknownNameError
from ..dmp import system as npsys
from ..dmp.fit import DEFAULT_REGULARIZATION

LAYER_MODES = ("rollout", "one-step")
SHARE_MODES = ("movement", "demo")
WEIGHT_MODES = ("closed-form", "learned")
FORCE_FITS = ("rollout", "ridge")


def target_force(
    y: torch.Tensor, dt: float, *, alpha: float, beta: float, tau: float = 1.0, goal: torch.Tensor | None = None
) -> torch.Tensor:
    """``tau^2 ydd - alpha (beta (g - y) - tau yd)``, shape (..., T, C), with derivatives as :func:`numpy.gradient`.

    ``goal`` (..., C) defaults to the last frame.
    """
    (yd,) = torch.gradient(y, spacing=dt, dim=-2, edge_order=2)
    (ydd,) = torch.gradient(yd, spacing=dt, dim=-2, edge_order=2)
    g = y[..., -1, :] if goal is None else goal
    return tau**2 * ydd - alpha * (beta * (g.unsqueeze(-2) - y) - tau * yd)


def _t(a: np.ndarray, dtype: torch.dtype) -> torch.Tensor:
    return torch.as_tensor(np.array(a, dtype=np.float64), dtype=dtype)


class LatentDMP(nn.Module):
    """One movement's DMP over latent trajectories ``z`` of shape (D, T, K).

    Parameters
    ----------
    basis : ndarray, shape (T, N)
        Normalised basis activations at each frame.
    dt, alpha, beta, tau
        The system (``tau`` is ``period / 2 pi`` for a rhythmic DMP).
    n_dims : int
        Latent size K.
    n_demos : int
        D (the closed form shares one set of weights across them).
    goal : ``last`` or ``mean``
        Discrete DMPs aim at the last frame, rhythmic ones at the mean.
    mode, weights, fit
        See the module docstring; ``fit`` is the closed form's target:
        ``rollout`` (trajectory space) or ``ridge`` (the target force).
    share : ``movement`` or ``demo``
        One set of closed-form weights for all demonstrations, or one each.
    """

    def __init__(
        self,
        basis: np.ndarray,
        *,
        dt: float,
        alpha: float,
        beta: float,
        tau: float,
        n_dims: int,
        n_demos: int,
        goal: str = "last",
        mode: str = "rollout",
        weights: str = "closed-form",
        fit: str = "rollout",
        regularization: float = DEFAULT_REGULARIZATION,
        share: str = "movement",
        dtype: torch.dtype = torch.float32,
    ) -> None:
        super().__init__()
        checks = (
            (mode, LAYER_MODES, "DMP layer"),
            (weights, WEIGHT_MODES, "DMP weights"),
            (fit, FORCE_FITS, "closed-form fit"),
            (share, SHARE_MODES, "weight sharing"),
        )
        for value, valid, kind in checks:
            if value not in valid:
                raise UnknownNameError(kind, value, valid)
        T, N = basis.shape
        self.dt, self.alpha, self.beta, self.tau = float(dt), float(alpha), float(beta), float(tau)
        self.goal_mode, self.mode, self.weight_mode, self.fit, self.share = goal, mode, weights, fit, share
        if share == "demo":
            n_demos = 1  # each demonstration solves for its own weights
        op = npsys.rollout_operator(T, self.dt, self.alpha, self.beta, self.tau)
        A = op.R @ basis  # (T, N): trajectory response to the weights
        design = A if fit == "rollout" else basis
        G = n_demos * design.T @ design
        lam = regularization * (np.trace(G) / N if np.trace(G) > 0 else 1.0)
        solve = np.linalg.solve(G + lam * np.eye(N), design.T)  # (N, T): weights from summed targets
        tr = npsys.transition(self.alpha, self.beta, self.tau, self.dt)
        self.register_buffer("basis", _t(basis, dtype))
        self.register_buffer("A", _t(A, dtype))
        self.register_buffer("solve", _t(solve, dtype))
        self.register_buffer("P", _t(op.P, dtype))
        Rg = op.R.sum(axis=1) * self.alpha * self.beta
        self.register_buffer("Rg", _t(Rg, dtype))
        # the free rollout is linear in z0, z1, z2 (its start and velocity) and the goal: one (T, 4) product
        c = 1.0 / (2.0 * self.dt)
        free_op = np.stack([op.P[:, 0] - 3.0 * c * op.P[:, 1], 4.0 * c * op.P[:, 1], -c * op.P[:, 1], Rg], axis=1)
        self.register_buffer("free_op", _t(free_op, dtype))
        self.register_buffer("start_index", torch.tensor([0, 1, 2, T - 1]))
        self.register_buffer("step", _t(np.array([tr.A[0, 0], tr.A[0, 1], tr.b0[0], tr.b1[0]]), dtype))
        if weights == "learned":
            self.w = nn.Parameter(torch.zeros(N, n_dims, dtype=dtype))

    # -- pieces ------------------------------------------------------------
    def start_state(self, z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """``(z0, zd0, g)`` of each demonstration, each (D, K)."""
        zd0 = (-3.0 * z[:, 0] + 4.0 * z[:, 1] - z[:, 2]) / (2.0 * self.dt)  # as numpy.gradient, edge_order=2
        g = z[:, -1] if self.goal_mode == "last" else z.mean(dim=1)
        return z[:, 0], zd0, g

    def free(self, z: torch.Tensor) -> torch.Tensor:
        """The rollout without forcing term from each demonstration's start, (D, T, K).

        ``P0 z0 + P1 zd0 + Rg g`` with ``zd0`` from the first three frames
        and ``g`` the last frame (or the mean): one product with ``free_op``.
        """
        if self.goal_mode == "last":
            points = z.index_select(1, self.start_index)
        else:
            points = torch.cat([z[:, :3], z.mean(dim=1, keepdim=True)], dim=1)
        return self.free_op @ points

    def target_force(self, z: torch.Tensor) -> torch.Tensor:
        g = self.start_state(z)[2]
        return target_force(z, self.dt, alpha=self.alpha, beta=self.beta, tau=self.tau, goal=g)

    def weights(self, z: torch.Tensor, free: torch.Tensor | None = None) -> torch.Tensor:
        """Forcing weights: the learned ones (N, K), or the closed form for ``z``.

        The closed form shares one set (N, K) across the demonstrations, or
        with ``share="demo"`` solves one per demonstration (D, N, K).
        """
        if self.weight_mode == "learned":
            return self.w
        if self.fit == "rollout":
            target = z - (self.free(z) if free is None else free)
        else:
            target = self.target_force(z)
        if self.share == "demo":
            return self.solve @ target
        return self.solve @ target.sum(dim=0)

    # -- forward -----------------------------------------------------------
    def forward(self, z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """What the DMP makes of ``z`` (D, T, K), and the weights it used (N, K)."""
        free = self.free(z)
        w = self.weights(z, free)
        if self.mode == "rollout":
            return free + self.A @ w, w
        f = self.basis @ w  # (T, K) or (D, T, K)
        (zd,) = torch.gradient(z, spacing=self.dt, dim=1, edge_order=2)
        g = self.start_state(z)[2]
        a00, a01, b0, b1 = self.step
        v = self.alpha * self.beta * g[:, None, :] + (f if f.dim() == 3 else f[None])
        pred = a00 * z[:, :-1] + a01 * zd[:, :-1] + b0 * v[:, :-1] + b1 * v[:, 1:]
        return torch.cat([z[:, :1], pred], dim=1), w

    def force_error(self, z: torch.Tensor) -> torch.Tensor:
        """Relative error of the forcing term on the target force: |f_target - Phi w|^2 / |f_target|^2."""
        f = self.target_force(z)
        w = self.weights(z)
        fw = self.basis @ w
        resid = f - (fw if fw.dim() == 3 else fw[None])
        return resid.square().mean() / f.detach().square().mean().clamp_min(1e-12)
