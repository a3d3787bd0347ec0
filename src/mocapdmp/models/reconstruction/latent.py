"""``latent``: the latent trajectory that explains the observed channels, with a DMP as its prior.

Per-frame latents ``Z`` (T, K) minimise the (degree-weighted) error of the
decoded frames on the observed entries plus ``prior`` times their distance
from the closest trajectory of a DMP started from ``Z``'s own state (the
DMP's closed-form fit to ``Z``, rolled out: a DMP prior on the path).

Which DMP (option ``dmp``):

``model`` (default)
    The movement's own DMP from the checkpoint: its bases, gains and, for a
    rhythmic movement, its period (or the period the fully observed
    channels show, when they repeat) with the phase aligned to the encoded
    frames; its learned forcing weights are the prior mean of the
    closed-form weights (option ``weights``: the strength of that pull,
    relative to the data term's scale; 0 uses only the DMP's structure).
``fresh``
    A DMP fitted to this recording alone: rhythmic when the fully observed
    channels repeat (``2 harmonics + 2`` bases, at least 8), otherwise
    discrete with the model's basis density.

When the fully observed channels repeat, each channel also gets a periodic
residual (option ``harmonics``: a short Fourier series of that period,
ridge-regularised by ``residual_ridge``) fitted on its own observed frames:
the decoder supplies what the rest of the body implies, the residual what
this recording's own earlier cycles showed about the channel. ``Z`` starts
from the encoder's reading of the observed frames (``dae`` for a denoising
model) and is held near it (option ``anchor``) when the missing channels
are missing in every frame; solved jointly with L-BFGS.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from ...core.errors import DataError, UnknownNameError
from ...core.options import bounded
from ...dmp import DiscreteDMP, RhythmicDMP, canonical_phase, estimate_period, fourier_design, rollout_operator
from ..base import Model, Movement
from .method import Filled, Method

PRIOR_DMPS = ("model", "fresh")


@dataclass(frozen=True)
class LatentOptions:
    """Settings of the ``latent`` method (see the module docstring).

    Every number is finite and at least 0; ``iterations`` at least 1.

    Attributes
    ----------
    dmp : ``model`` or ``fresh``
        Which DMP is the prior.
    prior : float
        Weight of the DMP prior against the observed-data error (0: none).
    weights : float
        ``dmp=model``: pull of the closed-form weights towards the learned ones.
    harmonics : int
        Harmonics of the periodic residual (0: no residual).
    residual_ridge : float
        Relative ridge on the residual's coefficients.
    anchor : float or None
        Pull towards the encoder's latents; default 30 when every missing
        channel is missing in every frame, else 0.
    iterations : int
        L-BFGS iterations.
    """

    dmp: str = "model"
    prior: float = bounded(30.0, min=0)  # chosen on the validation walks 35_31, 35_32 (benchmarks/tune_latent.py)
    weights: float = bounded(1.0, min=0)
    harmonics: int = bounded(4, min=0)
    residual_ridge: float = bounded(0.3, min=0)
    anchor: float | None = bounded(None, min=0)
    iterations: int = bounded(300, min=1)


def observed_period(values: np.ndarray, observed: np.ndarray, dt: float) -> float | None:
    """The period of the channels observed in every frame, or None if they show no repetition."""
    full = observed.all(axis=0)
    if full.sum() < 1 or values.shape[0] < 8:
        return None
    try:
        return estimate_period(values[:, full], dt)
    except DataError:
        return None


def bases_per_second(model: Model) -> float:
    """How densely the model's movements place their DMP bases (bases per second)."""
    rates = [mv.dmp.n_bases / max((mv.dmp.n_frames_ - 1) * mv.dt, 1e-9) for mv in model.movements.values()]
    return float(np.mean(rates)) if rates else 13.0


@dataclass(frozen=True)
class DMPPrior:
    """A DMP over a (T, K) path as arrays: what its closed-form fit needs.

    ``basis`` (T, N) at each frame, the rollout operator's ``P`` (T, 2) and
    ``R`` (T, T) at frame interval ``dt``, the gains, the goal rule
    (``last`` or ``mean``), and optionally prior weights ``w0`` (N, K) with
    their relative ``strength``.
    """

    basis: np.ndarray
    P: np.ndarray
    R: np.ndarray
    dt: float
    alpha: float
    beta: float
    goal: str
    w0: np.ndarray | None = None
    strength: float = 0.0
    regularization: float = 1e-6

    def smoother(self, dtype: torch.dtype = torch.float32) -> Callable[[torch.Tensor], torch.Tensor]:
        """``fit(Z)``: the DMP's closest rollout to ``Z`` (T, K) from ``Z``'s own start, differentiable."""
        A = self.R @ self.basis
        G = A.T @ A
        N = G.shape[0]
        scale = np.trace(G) / N if np.trace(G) > 0 else 1.0
        strength = self.strength if self.w0 is not None else 0.0
        solve = np.linalg.inv(G + (self.regularization + strength) * scale * np.eye(N))
        A_t, solve_t, P_t = (torch.as_tensor(np.array(a), dtype=dtype) for a in (A, solve, self.P))
        rg = torch.as_tensor(self.R.sum(axis=1) * self.alpha * self.beta, dtype=dtype)
        pull = None if not strength else torch.as_tensor(strength * scale * self.w0, dtype=dtype)

        def fit(Z: torch.Tensor) -> torch.Tensor:
            zd0 = (-1.5 * Z[0] + 2.0 * Z[1] - 0.5 * Z[2]) / self.dt  # numpy.gradient's edge rule
            g = Z[-1] if self.goal == "last" else Z.mean(dim=0)
            free = P_t[:, :1] * Z[:1] + P_t[:, 1:] * zd0[None] + rg[:, None] * g[None]
            rhs = A_t.T @ (Z - free)
            if pull is not None:
                rhs = rhs + pull
            return free + A_t @ (solve_t @ rhs)

        return fit


def _make_prior(basis: np.ndarray, dt: float, alpha: float, beta: float, tau: float, goal: str, **kw: Any) -> DMPPrior:
    op = rollout_operator(basis.shape[0], float(dt), float(alpha), float(beta), float(tau))
    return DMPPrior(basis=basis, P=np.asarray(op.P), R=np.asarray(op.R), dt=float(dt), alpha=alpha, beta=beta, goal=goal, **kw)


def fresh_prior(model: Model, T: int, dt: float, period: float | None, harmonics: int) -> DMPPrior:
    """A DMP of this recording alone (see the module docstring)."""
    if period is not None:
        rdmp = RhythmicDMP(n_bases=max(8, 2 * harmonics + 2), period=period)
        basis = rdmp.setup(T, dt)
        return _make_prior(basis, dt, rdmp.alpha, rdmp.beta_, rdmp.tau_, "mean")
    n_bases = int(np.clip(round(bases_per_second(model) * (T - 1) * dt), 4, max(4, T // 2)))
    ddmp = DiscreteDMP(n_bases=n_bases)
    basis = ddmp.setup(T, dt)
    return _make_prior(basis, dt, ddmp.alpha, ddmp.beta_, 1.0, "last")


def align_phase(dmp: RhythmicDMP, z: np.ndarray, dt: float, period: float, n_grid: int = 96) -> float:
    """The start phase (radians) at which the movement's limit cycle best matches the path ``z`` (T, K).

    The movement's cycle is its DMP rolled out over two periods from its
    stored start (the second cycle is the settled one); ``z`` is compared
    with that cycle at every start phase of a grid, at ``z``'s own period.
    """
    steps = max(16, int(round(dmp.period_ / dmp.dt_)))
    cycle = dmp.rollout(n_frames=2 * steps + 1)[steps:]  # (steps + 1, K), phase 0 .. 2 pi
    grid = np.linspace(0.0, 2.0 * np.pi, cycle.shape[0])
    phases = 2.0 * np.pi * np.arange(z.shape[0]) * dt / period
    best, best_err = 0.0, np.inf
    for phi0 in np.linspace(0.0, 2.0 * np.pi, n_grid, endpoint=False):
        at = np.mod(phi0 + phases, 2.0 * np.pi)
        template = np.stack([np.interp(at, grid, cycle[:, k]) for k in range(cycle.shape[1])], axis=1)
        err = float(np.sum((template - z) ** 2))
        if err < best_err:
            best, best_err = float(phi0), err
    return best


def movement_prior(mv: Movement, T: int, dt: float, z: np.ndarray, period: float | None, strength: float) -> DMPPrior:
    """The movement's own DMP over a path of ``T`` frames at ``dt`` (see the module docstring)."""
    dmp = mv.dmp
    if isinstance(dmp, RhythmicDMP):
        p = dmp.period_ if period is None else period
        tau = p / (2.0 * np.pi)
        phi0 = align_phase(dmp, z, dt, p)
        basis = dmp._basis(phi0 + np.arange(T) * dt / tau)
        return _make_prior(basis, dt, dmp.alpha, dmp.beta_, tau, "mean", w0=dmp.weights_, strength=strength,
                           regularization=dmp.regularization)  # fmt: skip
    assert isinstance(dmp, DiscreteDMP)
    tau = (T - 1) * dt / max((dmp.n_frames_ - 1) * dmp.dt_, 1e-12)
    basis = dmp._basis(canonical_phase(T, dt, alpha_s=dmp.alpha_s, tau=tau))
    w0 = None if dmp.scaled else dmp.weights_
    return _make_prior(basis, dt, dmp.alpha, dmp.beta_, tau, "last", w0=w0, strength=strength,
                       regularization=dmp.regularization)  # fmt: skip


@dataclass(frozen=True)
class LatentSolution:
    """What the ``latent`` method found for a recording (all at the model's frames).

    Attributes
    ----------
    values : ndarray, shape (T, C)
        The prediction of every entry (channel units): ``decoded`` plus the
        residual (summed in the solver's precision).
    z : ndarray, shape (T, K)
        The latent path.
    decoded : ndarray, shape (T, C)
        ``model.decode(z)`` (channel units).
    residual : ndarray, shape (T, C), or None
        The periodic residual added to ``decoded`` (None when there is none:
        ``harmonics=0``, no repetition in the fully observed channels, or
        nothing missing).
    prior : str
        ``model`` (the movement's own DMP), ``fresh`` (a DMP of the recording) or ``none``.
    notes : tuple of str
    """

    values: np.ndarray
    z: np.ndarray
    decoded: np.ndarray
    residual: np.ndarray | None
    prior: str
    notes: tuple[str, ...] = ()


class Latent(Method):
    name = "latent"
    summary = "the latent path that explains the observed channels, with the model's DMP as prior"
    Options = LatentOptions

    def __init__(self, model: Model, options: LatentOptions) -> None:
        if options.dmp not in PRIOR_DMPS:
            raise UnknownNameError("option dmp of method latent", options.dmp, PRIOR_DMPS)
        super().__init__(model, options)

    def fill(self, values: np.ndarray, observed: np.ndarray, dt: float, label: str | None = None) -> Filled:
        found = self.solve(values, observed, dt, label)
        return Filled(np.where(observed, values, found.values), found.notes)

    def solve(self, values: np.ndarray, observed: np.ndarray, dt: float, label: str | None = None) -> LatentSolution:
        """The latent path (and periodic residual) that explain ``values`` (T, C) where ``observed``; see :meth:`fill`."""
        o = self.options
        model = self.model
        T = values.shape[0]
        notes: list[str] = []
        mean, std = model.normaliser
        z_start = model.encode_observed(values, observed)
        xn = np.where(observed, (values - mean) / std, 0.0)
        w = std**2 / np.mean(std**2)
        f32 = torch.float32
        x_t = torch.as_tensor(xn, dtype=f32)
        m_t = torch.as_tensor(observed * w, dtype=f32)
        n_obs = float(observed.sum())
        anchor = o.anchor
        if anchor is None:
            partly = ~observed.all(axis=0)
            anchor = 30.0 if partly.any() and not observed[:, partly].any() else 0.0
        Z = torch.nn.Parameter(torch.as_tensor(z_start, dtype=f32))
        z_anchor = torch.as_tensor(z_start, dtype=f32)
        z_scale = float(np.var(z_start)) + 1e-9
        params = [Z]
        period = observed_period(values, observed, dt) if (o.harmonics > 0 or o.prior > 0) else None
        smooth = None
        used = "none"
        if o.prior > 0 and T >= 6:
            mv = self._movement(label)
            if o.dmp == "model" and mv is not None:
                prior = movement_prior(mv, T, dt, z_start, period, o.weights)
                notes.append(f"latent: the prior is movement {mv.label!r}'s DMP")
                used = "model"
            else:
                if o.dmp == "model":
                    notes.append("latent: the motion's movement is not known (no label): a DMP of the recording is the prior")
                prior = fresh_prior(model, T, dt, period, o.harmonics)
                used = "fresh"
            smooth = prior.smoother(f32)
        use_residual = period is not None and o.harmonics > 0 and not observed.all()
        if use_residual:
            F = torch.as_tensor(fourier_design(T, dt, period, o.harmonics), dtype=f32)
            gram = float((F.T @ F).diagonal().mean())
            C = torch.nn.Parameter(torch.zeros(F.shape[1], values.shape[1], dtype=f32))
            params.append(C)
        opt = torch.optim.LBFGS(params, lr=1.0, max_iter=o.iterations, tolerance_change=1e-10, line_search_fn="strong_wolfe")

        def predict() -> torch.Tensor:
            out = model.decode_torch(Z)
            return out + F @ C if use_residual else out

        def closure() -> torch.Tensor:
            opt.zero_grad()
            loss = ((predict() - x_t).square() * m_t).sum() / n_obs
            if smooth is not None:
                loss = loss + o.prior * (Z - smooth(Z)).square().mean() / z_scale
            if use_residual:
                loss = loss + o.residual_ridge * gram * C.square().sum() / n_obs
            if anchor > 0:
                loss = loss + anchor * (Z - z_anchor).square().mean() / z_scale
            loss.backward()
            return loss

        opt.step(closure)
        with torch.no_grad():
            out = predict().double().cpu().numpy() * std + mean
            decoded = model.decode_torch(Z).double().cpu().numpy() * std + mean
            residual = (F @ C).double().cpu().numpy() * std if use_residual else None
            z = Z.detach().double().cpu().numpy()
        return LatentSolution(values=out, z=z, decoded=decoded, residual=residual, prior=used, notes=tuple(notes))

    def _movement(self, label: str | None) -> Movement | None:
        if label is not None and label in self.model.movements:
            return self.model.movements[label]
        if len(self.model.movements) == 1:
            return next(iter(self.model.movements.values()))
        return None
