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
are missing in every frame; solved jointly with L-BFGS (scipy's L-BFGS-B,
in float64, through the model's :meth:`~mocapdmp.models.model.Model.decode_vjp`:
no torch).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core.errors import DataError, UnknownNameError
from ...core.options import bounded
from ...dmp import DiscreteDMP, RhythmicDMP, canonical_phase, estimate_period, fourier_design, rollout_operator
from ..model import Model
from ..movements import Movement
from ..minimise import minimise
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
    # prior and weights: chosen on the validation walks 35_31, 35_32 by models that never saw the reported walks
    # (benchmarks/tune_latent.py, docs/benchmarks.md); every other option was best at its default there
    prior: float = bounded(10.0, min=0)
    weights: float = bounded(9.0, min=0)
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
    if not rates:
        raise DataError("the model knows no movement: there is no DMP to take a basis density from")
    return float(np.mean(rates))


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

    def smoother(self) -> Callable[[np.ndarray], tuple[np.ndarray, Callable[[np.ndarray], np.ndarray]]]:
        """``Z -> (Z - fit(Z), adjoint)``: how far the path ``Z`` (T, K) is from the DMP's closest rollout to it.

        ``fit(Z)`` is the DMP fitted in closed form to ``Z`` and rolled out
        from ``Z``'s own start (position, velocity by numpy.gradient's edge
        rule, goal): an affine map of ``Z``. ``adjoint(G)`` applies the
        transpose of the residual's linear part, so the gradient of
        ``sum(r ** 2)`` is ``2 * adjoint(r)``. Everything is in the factored
        form (T x N bases, T x 2 start response): no T x T matrix.
        """
        A = self.R @ self.basis
        G = A.T @ A
        N = G.shape[0]
        scale = np.trace(G) / N if np.trace(G) > 0 else 1.0
        strength = self.strength if self.w0 is not None else 0.0
        S = np.linalg.inv(G + (self.regularization + strength) * scale * np.eye(N))
        P0, P1 = self.P[:, :1], self.P[:, 1:2]
        rg = (self.R.sum(axis=1) * self.alpha * self.beta)[:, None]
        pull = 0.0 if not strength else S @ (strength * scale * self.w0)
        edge = np.array([-1.5, 2.0, -0.5]) / self.dt  # numpy.gradient's edge rule for the start velocity
        last = self.goal == "last"

        def free(Z: np.ndarray) -> np.ndarray:
            g = Z[-1] if last else Z.mean(axis=0)
            return P0 * Z[:1] + P1 * (edge @ Z[:3])[None] + rg * g[None]

        def free_t(Gm: np.ndarray) -> np.ndarray:
            out = np.zeros_like(Gm)
            out[0] += P0[:, 0] @ Gm
            out[:3] += edge[:, None] * (P1[:, 0] @ Gm)[None]
            goal = rg[:, 0] @ Gm
            if last:
                out[-1] += goal
            else:
                out += goal[None] / Gm.shape[0]
            return out

        def residual(Z: np.ndarray) -> tuple[np.ndarray, Callable[[np.ndarray], np.ndarray]]:
            f = free(Z)
            fit = f + A @ (S @ (A.T @ (Z - f)) + pull)

            def adjoint(Gm: np.ndarray) -> np.ndarray:
                H = A @ (S.T @ (A.T @ Gm))
                return Gm - (free_t(Gm) + H - free_t(H))

            return Z - fit, adjoint

        return residual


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
        objective, x0, solution = self.problem(values, observed, dt, label)
        return solution(minimise(objective, x0, self.options.iterations))

    def problem(
        self, values: np.ndarray, observed: np.ndarray, dt: float, label: str | None = None
    ) -> tuple[Callable[[np.ndarray], tuple[float, np.ndarray]], np.ndarray, Callable[[np.ndarray], LatentSolution]]:
        """What :meth:`solve` minimises: ``(objective, x0, solution)``.

        ``objective(theta)`` is the loss and its gradient at the flat vector
        ``theta`` (the latent path, then the residual's coefficients), ``x0``
        the start (the encoder's latents, no residual) and ``solution(theta)``
        the :class:`LatentSolution` at ``theta``.
        """
        o = self.options
        model = self.model
        T = values.shape[0]
        notes: list[str] = []
        mean, std = model.normaliser
        z_start = model.encode_observed(values, observed)
        xn = np.where(observed, (values - mean) / std, 0.0)
        m = observed * (std**2 / np.mean(std**2))  # the data term weights channels by their variance (degrees)
        n_obs = float(observed.sum())
        anchor = o.anchor
        if anchor is None:
            partly = ~observed.all(axis=0)
            anchor = 30.0 if partly.any() and not observed[:, partly].any() else 0.0
        K = z_start.shape[1]
        z_scale = float(np.var(z_start)) + 1e-9
        period = observed_period(values, observed, dt) if (o.harmonics > 0 or o.prior > 0) else None
        smooth = None
        used = "none"
        if o.prior > 0 and T >= 6:
            mv = self._movement(label)
            if o.dmp == "model" and mv is not None:
                prior = movement_prior(mv, T, dt, z_start, period, o.weights)
                notes.append(f"latent: the prior is the DMP of movement {mv.label!r}")
                used = "model"
            else:
                if o.dmp == "model":
                    notes.append("latent: the motion's movement is not known (no label): a DMP of the recording is the prior")
                prior = fresh_prior(model, T, dt, period, o.harmonics)
                used = "fresh"
            smooth = prior.smoother()
        use_residual = period is not None and o.harmonics > 0 and not observed.all()
        F = fourier_design(T, dt, period, o.harmonics) if use_residual else np.zeros((T, 0))
        gram = float((F.T @ F).diagonal().mean()) if use_residual else 0.0
        n_z, C = T * K, values.shape[1]

        def objective(theta: np.ndarray) -> tuple[float, np.ndarray]:
            Z, coef = theta[:n_z].reshape(T, K), theta[n_z:].reshape(F.shape[1], C)
            decoded, pullback = model.decode_vjp(Z)
            diff = (decoded - mean) / std + F @ coef - xn  # in normalised units
            loss = float(np.sum(diff**2 * m)) / n_obs
            g_out = 2.0 * diff * m / n_obs
            gZ, gC = pullback(g_out / std), F.T @ g_out
            if smooth is not None:
                r, adjoint = smooth(Z)
                loss += o.prior * float(np.mean(r**2)) / z_scale
                gZ = gZ + (2.0 * o.prior / (n_z * z_scale)) * adjoint(r)
            if use_residual:
                loss += o.residual_ridge * gram * float(np.sum(coef**2)) / n_obs
                gC = gC + (2.0 * o.residual_ridge * gram / n_obs) * coef
            if anchor > 0:
                d = Z - z_start
                loss += anchor * float(np.mean(d**2)) / z_scale
                gZ = gZ + (2.0 * anchor / (n_z * z_scale)) * d
            return loss, np.concatenate([gZ.ravel(), gC.ravel()])

        def solution(theta: np.ndarray) -> LatentSolution:
            z = theta[:n_z].reshape(T, K)
            decoded = model.decode_vjp(z)[0]
            residual = F @ theta[n_z:].reshape(F.shape[1], C) * std if use_residual else None
            out = decoded if residual is None else decoded + residual
            return LatentSolution(values=out, z=z, decoded=decoded, residual=residual, prior=used, notes=tuple(notes))

        return objective, np.concatenate([z_start.ravel(), np.zeros(F.shape[1] * C)]), solution

    def _movement(self, label: str | None) -> Movement | None:
        movements = self.model.movements
        if label in movements or len(movements) == 1:
            return movements.pick(label if label in movements else None)
        return None
