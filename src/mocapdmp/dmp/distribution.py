r"""Variation across demonstrations: a distribution over a rhythmic DMP's parameters, conditioning, sampling.

The parameters of one movement are ``theta = [vec(W), g]``: the forcing
weights (N, K) row by row, then the anchor (K,). A phase-aligned fit
(:meth:`mocapdmp.dmp.RhythmicDMP.fit_demos`) keeps each demonstration's own
``theta_d`` and period; :class:`WeightDistribution` is the Gaussian they
suggest, kept in the principal subspace of their scatter::

    theta = mean + U a,   a ~ N(0, I_r),   period ~ N(period_mean, period_std^2)

with ``mean`` the shared fit and ``U`` (P, r) the principal directions scaled
by their standard deviations (r <= D - 1: a handful of demonstrations cannot
say more). It is stored as two arrays and two numbers (:meth:`state`).

Given the first frames of a new trial, the rollout from its observed first
state is affine in ``theta`` at a fixed start phase and period
(:func:`rollout_design`), so a start phase is found by least squares
(:func:`fit_phase`) and the parameters' Gaussian posterior is closed form
(:func:`posterior`, ProMP-style conditioning on DMP parameters). Residuals
are compared as ``r L`` with ``L`` a factor of a metric of the space
(:func:`pullback_factor`: for an autoencoder the decoder's pull-back of
degrees, so latent errors count as joint-angle errors).

:func:`sample_within` draws new parameter sets and rejects those whose
rendered movement leaves a box (the joint limits).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..core.errors import ConfigError, UnknownNameError
from .basis import von_mises_basis
from .rhythmic import TWO_PI, RhythmicDMP
from .system import rollout_operator

PARTS = ("all", "anchor", "weights")
"""Which parameters a distribution lets vary (the others stay at the mean)."""


def theta_of(weights: np.ndarray, anchor: np.ndarray) -> np.ndarray:
    """``[vec(W), g]`` from weights (N, K) and an anchor (K,), shape (N*K + K,)."""
    return np.concatenate([np.asarray(weights, dtype=np.float64).ravel(), np.asarray(anchor, dtype=np.float64)])


def split_theta(theta: np.ndarray, n_dims: int) -> tuple[np.ndarray, np.ndarray]:
    """Weights (N, K) and anchor (K,) of a parameter vector (N*K + K,)."""
    theta = np.asarray(theta, dtype=np.float64)
    return theta[:-n_dims].reshape(-1, n_dims), theta[-n_dims:]


def demo_thetas(dmp: RhythmicDMP) -> np.ndarray:
    """Each demonstration's parameters, shape (D, N*K + K)."""
    if not dmp.has_demos:
        raise ConfigError("the DMP holds no per-demonstration fits (fitted before they were kept)")
    assert dmp.demo_weights_ is not None and dmp.demo_anchors_ is not None
    D = dmp.demo_weights_.shape[0]
    return np.concatenate([dmp.demo_weights_.reshape(D, -1), dmp.demo_anchors_], axis=1)


@dataclass(frozen=True)
class WeightDistribution:
    """A Gaussian over ``theta`` in a low-dimensional subspace, and the period's mean and spread.

    Attributes
    ----------
    mean : ndarray, shape (P,)
    factor : ndarray, shape (P, r)
        Covariance ``factor @ factor.T``.
    period_mean, period_std : float
        Seconds.
    """

    mean: np.ndarray
    factor: np.ndarray
    period_mean: float
    period_std: float

    @property
    def rank(self) -> int:
        return int(self.factor.shape[1])

    @property
    def cov(self) -> np.ndarray:
        return self.factor @ self.factor.T

    @classmethod
    def from_fits(
        cls,
        thetas: np.ndarray,
        periods: np.ndarray,
        *,
        mean: np.ndarray | None = None,
        variance: float = 0.9,
        part: str = "all",
        n_dims: int | None = None,
    ) -> WeightDistribution:
        """The distribution of per-demonstration parameters ``thetas`` (D, P).

        ``variance``: the fraction of their scatter the kept directions explain
        (at most D - 1 directions). ``mean``: the centre (default their mean; a
        shared fit is the natural one). ``part``: ``anchor`` or ``weights`` lets
        only that part vary (``n_dims``, the anchor's size, is then needed).
        """
        thetas = np.asarray(thetas, dtype=np.float64)
        periods = np.asarray(periods, dtype=np.float64)
        if thetas.ndim != 2 or periods.shape != (thetas.shape[0],):
            raise ConfigError(f"expected thetas (D, P) and periods (D,), got {thetas.shape} and {periods.shape}")
        if not 0.0 < variance <= 1.0:
            raise ConfigError(f"variance must be in (0, 1], got {variance!r}")
        if part not in PARTS:
            raise UnknownNameError("distribution part", part, PARTS)
        D, P = thetas.shape
        x = thetas - thetas.mean(axis=0)
        if part != "all":
            if n_dims is None:
                raise ConfigError("the anchor's size (n_dims) is needed to vary only a part")
            keep = np.zeros(P, dtype=bool)
            keep[-n_dims:] = True
            x[:, ~keep if part == "anchor" else keep] = 0.0
        U, s, _ = np.linalg.svd(x.T / np.sqrt(max(D - 1, 1)), full_matrices=False)
        var = s**2
        total = float(var.sum())
        if D < 2 or total <= 0:
            r = 0
        else:
            r = int(np.searchsorted(np.cumsum(var) / total, variance) + 1)
            r = min(r, D - 1, len(s))
        centre = thetas.mean(axis=0) if mean is None else np.asarray(mean, dtype=np.float64)
        std = float(np.std(periods, ddof=1)) if D > 1 else 0.0
        return cls(mean=centre, factor=U[:, :r] * s[:r], period_mean=float(periods.mean()), period_std=std)

    @classmethod
    def of_dmp(cls, dmp: RhythmicDMP, *, part: str = "all", variance: float = 0.9) -> WeightDistribution:
        """The distribution of a phase-aligned DMP's demonstrations, centred on its shared fit."""
        assert dmp.demo_periods_ is not None
        return cls.from_fits(demo_thetas(dmp), dmp.demo_periods_, mean=theta_of(dmp.weights_, dmp.anchor_),
                             variance=variance, part=part, n_dims=dmp.anchor_.size)  # fmt: skip

    def coordinates(self, thetas: np.ndarray) -> np.ndarray:
        """The coordinates ``a`` (n, r) of parameter vectors (n, P) in the distribution's subspace (least squares)."""
        x = np.atleast_2d(np.asarray(thetas, dtype=np.float64)) - self.mean
        if self.rank == 0:
            return np.zeros((x.shape[0], 0))
        return np.linalg.lstsq(self.factor, x.T, rcond=None)[0].T

    def draw(self, rng: np.random.Generator, *, period_clip: float = 0.2) -> tuple[np.ndarray, float, np.ndarray]:
        """One ``(theta, period, a)``: a parameter vector, a period (within ``period_clip`` of the mean) and its coordinates."""
        a = rng.standard_normal(self.rank)
        low, high = (1.0 - period_clip) * self.period_mean, (1.0 + period_clip) * self.period_mean
        period = float(np.clip(rng.normal(self.period_mean, self.period_std), low, high))
        return self.mean + self.factor @ a, period, a

    # -- as data (checkpoints) ---------------------------------------------------
    def state(self, prefix: str = "dist_") -> tuple[dict[str, np.ndarray], dict[str, float]]:
        """Arrays and attributes to store (no pickle)."""
        arrays = {f"{prefix}mean": self.mean, f"{prefix}factor": self.factor}
        return arrays, {f"{prefix}period_mean": self.period_mean, f"{prefix}period_std": self.period_std}

    @classmethod
    def from_state(cls, arrays: dict[str, np.ndarray], attrs: dict, prefix: str = "dist_") -> WeightDistribution | None:
        """The distribution :meth:`state` stored, or None where there is none (older files)."""
        if f"{prefix}mean" not in arrays:
            return None
        mean = np.asarray(arrays[f"{prefix}mean"], dtype=np.float64)
        factor = np.asarray(arrays[f"{prefix}factor"], dtype=np.float64)
        if mean.ndim != 1 or factor.ndim != 2 or factor.shape[0] != mean.shape[0]:
            raise ConfigError(f"distribution arrays do not fit: mean {mean.shape}, factor {factor.shape}")
        return cls(mean=mean, factor=factor, period_mean=float(attrs[f"{prefix}period_mean"]),
                   period_std=float(attrs[f"{prefix}period_std"]))  # fmt: skip


# -- the rollout as an affine map of theta -------------------------------------------


@dataclass(frozen=True)
class RolloutDesign:
    """A rollout of ``n_frames`` from a fixed start at a fixed start phase and period: ``y = free + A theta``.

    ``free`` (T, K) is the response to the start state; ``A`` is block-diagonal
    over channels: ``response`` (T, N) to each channel's weights and
    ``anchor_response`` (T,) to its anchor (:meth:`apply`).
    """

    free: np.ndarray
    response: np.ndarray
    anchor_response: np.ndarray

    def apply(self, theta: np.ndarray) -> np.ndarray:
        """``A @ theta`` for theta (P,) or a matrix of them (P, r): shape (T, K) or (T, K, r)."""
        K = self.free.shape[1]
        N = self.response.shape[1]
        th = theta[:, None] if theta.ndim == 1 else theta
        W = th[: N * K].reshape(N, K, -1)
        out = np.einsum("tn,nkr->tkr", self.response, W) + self.anchor_response[:, None, None] * th[N * K :][None]
        return out[..., 0] if theta.ndim == 1 else out


def rollout_design(
    dmp: RhythmicDMP, n_frames: int, *, phase: float, period: float, y0: np.ndarray, yd0: np.ndarray,
    dt: float | None = None,
) -> RolloutDesign:  # fmt: skip
    """The rollout from ``(y0, yd0)`` at start ``phase`` and ``period`` as an affine map of theta."""
    dt = dmp.dt_ if dt is None else float(dt)
    tau = float(period) / TWO_PI
    op = rollout_operator(int(n_frames), dt, float(dmp.alpha), float(dmp.beta_), tau)
    phi = phase + TWO_PI * np.arange(n_frames) * dt / period
    response = op.R @ von_mises_basis(phi, dmp.centres_, dmp.h_)
    anchor_response = op.R @ np.full(n_frames, dmp.alpha * dmp.beta_)
    free = op.P[:, 0, None] * np.asarray(y0)[None] + op.P[:, 1, None] * np.asarray(yd0)[None]
    return RolloutDesign(free=free, response=response, anchor_response=anchor_response)


def observed_start(z_obs: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The first state of observed frames (K, D_z): frame 0 and its velocity (second order, as :func:`numpy.gradient`)."""
    if z_obs.shape[0] >= 3:
        return z_obs[0], np.gradient(z_obs[:3], dt, axis=0, edge_order=2)[0]
    if z_obs.shape[0] == 2:
        return z_obs[0], (z_obs[1] - z_obs[0]) / dt
    return z_obs[0], np.zeros(z_obs.shape[1])


# -- conditioning on observed frames ---------------------------------------------------


@dataclass(frozen=True)
class PhaseFit:
    """The start phase (and period) that best explain observed frames, and the criterion there."""

    phase: float
    period: float
    cost: float


def _residual(dmp: RhythmicDMP, z_obs: np.ndarray, phase: float, period: float, theta: np.ndarray,
              L: np.ndarray) -> tuple[RolloutDesign, np.ndarray]:  # fmt: skip
    y0, yd0 = observed_start(z_obs, dmp.dt_)
    design = rollout_design(dmp, z_obs.shape[0], phase=phase, period=period, y0=y0, yd0=yd0)
    r = (z_obs - design.free - design.apply(theta)) @ L
    return design, r


def _metric(metric: np.ndarray | None, n_dims: int) -> np.ndarray:
    return np.eye(n_dims) if metric is None else np.asarray(metric, dtype=np.float64)


def fit_phase(
    dmp: RhythmicDMP,
    z_obs: np.ndarray,
    *,
    metric: np.ndarray | None = None,
    fit_period: bool = False,
    period_std: float | None = None,
    period_mean: float | None = None,
    grid: int = 72,
    refinements: int = 2,
    period_grid: int = 15,
    period_span: float = 3.0,
) -> PhaseFit:
    """The start phase of observed frames ``z_obs`` (K, D_z): least squares over a phase grid, refined.

    The rollout from the frames' own first state with the shared weights and
    anchor is compared with them (``metric``: a factor ``L`` of the space's
    metric, residuals as ``r L``). With ``fit_period`` the period is searched
    too, within ``period_span`` standard deviations (``period_std``, default the
    demonstrations') of ``period_mean`` (default the movement's), with a Gaussian prior on it; the
    grid is even in the log of the period (``exp(+-span Ps / Pm)`` about ``Pm``: the linear grid to first
    order, and never a period at or below zero, however wide the spread). Each refinement searches
    5 x 5 points around the best, a quarter as wide.
    """
    z_obs = np.asarray(z_obs, dtype=np.float64)
    L = _metric(metric, z_obs.shape[1])
    theta = theta_of(dmp.weights_, dmp.anchor_)
    Pm = dmp.period_ if period_mean is None else float(period_mean)
    if period_std is not None:
        Ps = float(period_std)
    elif dmp.demo_periods_ is not None and len(dmp.demo_periods_) > 1:
        Ps = float(np.std(dmp.demo_periods_, ddof=1))
    else:
        Ps = 0.0
    s2 = _noise(dmp, L)
    fit_period = fit_period and Ps > 0

    def cost(phase: float, period: float) -> float:
        _, r = _residual(dmp, z_obs, phase, period, theta, L)
        c = 0.5 * float((r * r).sum()) / s2
        return c + (0.5 * ((period - Pm) / Ps) ** 2 if fit_period else 0.0)

    spread = Ps / Pm  # the grid's half-width in log period, per standard deviation
    periods = Pm * np.exp(spread * np.linspace(-period_span, period_span, period_grid)) if fit_period else np.array([Pm])
    best = min((cost(p0, P), p0, P) for P in periods for p0 in np.linspace(0.0, TWO_PI, grid, endpoint=False))
    width_phi = TWO_PI / grid
    width_log = spread * 2 * period_span / (period_grid - 1) if fit_period else 0.0
    for _ in range(refinements):
        c0, p0, P0 = best
        for dphi in np.linspace(-width_phi, width_phi, 5):
            for dlog in np.linspace(-width_log, width_log, 5) if fit_period else (0.0,):
                cand = (cost(p0 + dphi, P0 * np.exp(dlog)), p0 + dphi, P0 * float(np.exp(dlog)))
                best = min(best, cand)
        width_phi /= 4
        width_log /= 4
    c, p, P = best
    return PhaseFit(phase=float(np.mod(p, TWO_PI)), period=float(P), cost=float(c))


def _noise(dmp: RhythmicDMP, L: np.ndarray) -> float:
    """The observation noise per value in the metric: the per-demonstration fits' residual (1 if unknown)."""
    if dmp.noise_cov_ is None:
        return 1.0
    s2 = float(np.trace(L.T @ dmp.noise_cov_ @ L)) / L.shape[1]
    return s2 if s2 > 0 else 1.0


def posterior(
    dmp: RhythmicDMP,
    dist: WeightDistribution,
    z_obs: np.ndarray,
    *,
    phase: float,
    period: float,
    metric: np.ndarray | None = None,
    noise: float | None = None,
) -> np.ndarray:
    """The posterior mean of theta given observed frames ``z_obs`` (K, D_z), at a start phase and period.

    With ``theta = mean + U a``, ``a ~ N(0, I)``, the observations
    ``(z_obs - free) L = A theta L + e``, ``e ~ N(0, noise I)`` (default: the
    per-demonstration fit residual in the metric) give
    ``E[a | z] = (M^T M + noise I)^-1 M^T r`` with ``M = A U L`` and ``r`` the
    residual at the mean: one r x r Cholesky.
    """
    z_obs = np.asarray(z_obs, dtype=np.float64)
    K, Dz = z_obs.shape
    L = _metric(metric, Dz)
    s2 = _noise(dmp, L) if noise is None else float(noise)
    design, r = _residual(dmp, z_obs, phase, period, dist.mean, L)
    if dist.rank == 0:
        return dist.mean.copy()
    M = np.einsum("tdr,de->ter", design.apply(dist.factor), L).reshape(K * Dz, -1)
    chol = np.linalg.cholesky(M.T @ M + s2 * np.eye(dist.rank))
    a = np.linalg.solve(chol.T, np.linalg.solve(chol, M.T @ r.reshape(-1)))
    return dist.mean + dist.factor @ a


def pullback_factor(
    decode: Callable[[np.ndarray], np.ndarray], z: np.ndarray, *, weights: np.ndarray | None = None, eps: float = 1e-3
) -> np.ndarray:
    """A factor ``L`` (``G = L L^T``) of the decoder's mean pull-back metric over latent points ``z`` (n, D_z).

    ``G = mean_z J(z)^T diag(weights) J(z)``, ``J`` the decoder's Jacobian by central
    differences (step ``eps`` times each dimension's spread): a latent step then
    costs what the decoded (weighted) channels move.
    """
    z = np.asarray(z, dtype=np.float64)
    n, Dz = z.shape
    h = eps * np.maximum(z.std(axis=0), 1e-9)
    cols = []
    for i in range(Dz):
        dz = np.zeros(Dz)
        dz[i] = h[i]
        cols.append((decode(z + dz) - decode(z - dz)) / (2 * h[i]))  # (n, C)
    J = np.stack(cols, axis=-1)  # (n, C, D_z)
    w = np.ones(J.shape[1]) if weights is None else np.asarray(weights, dtype=np.float64)
    G = np.einsum("nci,c,ncj->ij", J, w, J) / n
    return np.linalg.cholesky(G + 1e-12 * max(float(np.trace(G)), 1e-300) * np.eye(Dz))


# -- sampling within a box ---------------------------------------------------------------


@dataclass(frozen=True)
class Draws:
    """Samples kept by :func:`sample_within`: thetas (n, P), periods (n,), and how many draws it cost."""

    thetas: np.ndarray
    periods: np.ndarray
    rejected: int
    shrunk: int


def sample_within(
    dist: WeightDistribution,
    n: int,
    rng: np.random.Generator,
    render: Callable[[np.ndarray, float], np.ndarray],
    low: np.ndarray,
    high: np.ndarray,
    *,
    tries: int = 20,
    bisections: int = 12,
    draw: Callable[[np.random.Generator], tuple[np.ndarray, float, np.ndarray]] | None = None,
) -> Draws:
    """``n`` draws whose rendered values stay within ``[low, high]`` per channel.

    ``render(theta, period)`` gives the values (T, C) a draw produces. A draw
    outside the box is redrawn (up to ``tries`` times); if every try leaves it,
    the last one is pulled towards the mean by bisection on the size of its
    deviation (the mean must be inside: if it is not, a ConfigError says so).
    ``draw(rng)`` gives one ``(theta, period, a)`` (default :meth:`WeightDistribution.draw`).
    """
    if n < 0:
        raise ConfigError(f"the number of samples must be >= 0, got {n}")

    def inside(theta: np.ndarray, period: float) -> bool:
        x = render(theta, period)
        return bool(np.all(x >= low) and np.all(x <= high))

    thetas, periods = [], []
    rejected = shrunk = 0
    for _ in range(n):
        for _attempt in range(tries):
            theta, period, a = (dist.draw if draw is None else draw)(rng)
            if inside(theta, period):
                break
            rejected += 1
        else:
            shrunk += 1
            if not inside(dist.mean, period):
                raise ConfigError("the movement's mean leaves the joint limits: no sample can stay within them")
            lo, hi = 0.0, 1.0
            for _ in range(bisections):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if inside(dist.mean + dist.factor @ (a * mid), period) else (lo, mid)
            theta = dist.mean + dist.factor @ (a * lo)
        thetas.append(theta)
        periods.append(period)
    P = dist.mean.shape[0]
    return Draws(thetas=np.array(thetas).reshape(n, P), periods=np.array(periods), rejected=rejected, shrunk=shrunk)
