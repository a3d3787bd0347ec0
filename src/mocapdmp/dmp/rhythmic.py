"""The rhythmic DMP: a limit cycle around an anchor, for periodic movement.

Walking and running are periodic. A discrete DMP replays the length it
saw; a rhythmic one walks on for any number of cycles. The phase follows
``tau phid = 1`` (so ``tau = period / (2 pi)``), the forcing term is
``f(phi) = r sum_i psi_i(phi) w_i / sum_i psi_i(phi)`` with von Mises bases,
and the transformation system is the discrete one with the anchor
(the demonstration's mean) as its goal.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.errors import ConfigError, DataError
from .basis import fourier_design, von_mises_basis, von_mises_centres, von_mises_width
from .discrete import as_demos, rollout
from .fit import DEFAULT_REGULARIZATION, FitProblem, derivatives, fit_weights


def estimate_period(y: np.ndarray, dt: float, *, min_period: float | None = None) -> float:
    """The period of a (multi-channel) periodic signal by autocorrelation, in seconds.

    The autocorrelations of the mean-removed, unit-variance channels are
    summed; the period is the lag of the highest peak after the first
    zero crossing, refined by a parabola through the peak and its neighbours.

    Parameters
    ----------
    y : array, shape (T, C) or (D, T, C)
    dt : float
    min_period : float, optional
        Ignore lags shorter than this (seconds).

    Raises
    ------
    DataError
        If no repetition is found (less than about one and a half cycles).
    """
    demos = as_demos(y)
    T = demos.shape[1]
    x = demos - demos.mean(axis=1, keepdims=True)
    std = x.std(axis=1, keepdims=True)
    x = np.where(std > 1e-12, x / np.where(std > 1e-12, std, 1.0), 0.0)
    n = 1 << int(np.ceil(np.log2(2 * T)))
    spec = np.fft.rfft(x, n=n, axis=1)
    ac = np.fft.irfft(spec * np.conj(spec), n=n, axis=1)[:, :T]
    ac = ac.sum(axis=(0, 2))
    ac = ac / ac[0] if ac[0] > 0 else ac
    # unbiased: divide by the overlap, but only trust lags up to 2/3 of the length
    lags = np.arange(T)
    ac = ac * T / np.maximum(T - lags, 1)
    limit = max(3, int(T * 2 / 3))
    first = int(np.argmax(ac[:limit] < 0)) if (ac[:limit] < 0).any() else 0
    if min_period is not None:
        first = max(first, int(np.ceil(min_period / dt)))
    if first == 0 or first >= limit - 1:
        raise DataError("no period found: a rhythmic DMP needs at least about one and a half cycles")
    seg = ac[first:limit]
    # the first clear peak: local maxima within 10% of the highest one
    peaks = [i for i in range(1, len(seg) - 1) if seg[i] >= seg[i - 1] and seg[i] >= seg[i + 1]]
    if not peaks:
        raise DataError("no period found: the autocorrelation has no peak")
    top = max(seg[i] for i in peaks)
    if top < 0.2:
        raise DataError(f"no period found: the best repetition correlates only {top:.2f}")
    k = first + next(i for i in peaks if seg[i] >= 0.9 * top)
    a, b, c = ac[k - 1], ac[k], ac[k + 1]
    denom = a - 2 * b + c
    offset = 0.5 * (a - c) / denom if denom != 0 else 0.0
    coarse = float((k + np.clip(offset, -0.5, 0.5)) * dt)
    return _refine_period(x, dt, coarse)


def _harmonic_residual(x: np.ndarray, dt: float, period: float, n_harmonics: int) -> float:
    """Residual energy of the least-squares fit of ``x`` (D, T, C) by a Fourier series of ``period``."""
    design = fourier_design(x.shape[1], dt, period, n_harmonics)
    flat = np.moveaxis(x, 1, 0).reshape(x.shape[1], -1)
    coef, *_ = np.linalg.lstsq(design, flat, rcond=None)
    return float(((flat - design @ coef) ** 2).sum())


def _refine_period(x: np.ndarray, dt: float, coarse: float, n_harmonics: int = 6) -> float:
    """Refine an autocorrelation estimate to the period whose harmonics explain ``x`` best.

    The autocorrelation peak is biased by the signal's ends and the sampling
    grid (about half a percent on a few cycles, which drifts a whole phase
    over a long generation); a bounded 1-D search around it on the residual
    of a harmonic fit removes that bias.
    """
    from scipy.optimize import minimize_scalar

    res = minimize_scalar(
        lambda p: _harmonic_residual(x, dt, p, n_harmonics),
        bounds=(0.9 * coarse, 1.1 * coarse),
        method="bounded",
        options={"xatol": 1e-6 * coarse},
    )
    return float(res.x) if res.success else coarse


@dataclass
class RhythmicDMP:
    """A rhythmic DMP per channel, all sharing one phase.

    Parameters
    ----------
    n_bases : int
        Von Mises basis functions per cycle.
    alpha, beta : float
        Gains; ``beta`` defaults to ``alpha / 4``.
    period : float, optional
        The period in seconds; estimated from the demonstrations if not given.
    width : str
        ``spacing`` or ``research`` (see :func:`mocapdmp.dmp.basis.von_mises_width`).
    fit : str
        Fit method (:data:`mocapdmp.dmp.fit.FITS`).
    regularization : float

    Attributes
    ----------
    weights_ : ndarray, shape (n_bases, n_channels)
    anchor_ : ndarray, shape (n_channels,)
        The attractor's centre (the demonstrations' mean).
    y0_, yd0_ : ndarray, shape (n_channels,)
        Start state (phase 0).
    period_ : float
        Seconds per cycle.
    dt_ : float
    n_frames_ : int
        Length of the demonstrations.
    """

    n_bases: int = 20
    alpha: float = 10.0
    beta: float | None = None
    period: float | None = None
    width: str = "spacing"
    fit: str = "rollout"
    regularization: float = DEFAULT_REGULARIZATION
    weights_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    centres_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    h_: float = 0.0
    anchor_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    y0_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    yd0_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    period_: float = 0.0
    dt_: float = 0.0
    n_frames_: int = 0

    @property
    def beta_(self) -> float:
        return self.alpha / 4.0 if self.beta is None else float(self.beta)

    @property
    def tau_(self) -> float:
        """``tau = period / (2 pi)``: the phase advances one radian per ``tau`` seconds."""
        return self.period_ / (2.0 * np.pi)

    @property
    def fitted(self) -> bool:
        return self.weights_ is not None

    def phase(self, n_frames: int, speed: float = 1.0, dt: float | None = None) -> np.ndarray:
        """The phase at each frame, radians from 0, for a period scaled by ``speed``."""
        return np.arange(n_frames) * (self.dt_ if dt is None else dt) / (self.tau_ * speed)

    def _basis(self, phi: np.ndarray, normalise: bool = True) -> np.ndarray:
        return von_mises_basis(phi, self.centres_, self.h_, normalise=normalise)

    def setup(self, n_frames: int, dt: float, demos: np.ndarray | None = None) -> np.ndarray:
        """Fix the period (given, or estimated from ``demos``), the grid and the bases.

        Returns the normalised basis at every frame, shape (n_frames, n_bases).
        """
        self.dt_, self.n_frames_ = float(dt), int(n_frames)
        if self.period is not None:
            self.period_ = float(self.period)
        elif demos is not None:
            self.period_ = estimate_period(demos, dt)
        elif not self.period_:
            raise ConfigError("a rhythmic DMP needs a period or demonstrations to estimate it from")
        if self.period_ <= 0:
            raise ConfigError(f"period must be positive, got {self.period_!r}")
        self.centres_ = von_mises_centres(self.n_bases)
        self.h_ = von_mises_width(self.n_bases, self.width)
        return self._basis(self.phase(n_frames))

    @property
    def system(self) -> dict[str, float | str]:
        """The settings a DMP layer needs: dt, alpha, beta, tau and the goal rule."""
        return {"dt": self.dt_, "alpha": self.alpha, "beta": self.beta_, "tau": self.tau_, "goal": "mean"}

    def fit_demos(self, y: np.ndarray, dt: float) -> RhythmicDMP:
        """Fit to one or several demonstrations (each one or more cycles).

        Parameters
        ----------
        y : array, shape (T, C) or (D, T, C)
        dt : float
        """
        demos = as_demos(y)
        D, T, C = demos.shape
        if not (self.fitted or self.period_) or self.n_frames_ != T or self.dt_ != dt:
            self.setup(T, dt, demos)
        anchor = demos.mean(axis=1)  # (D, C)
        phi = self.phase(T)
        problem = FitProblem(
            y=demos, goal=anchor, basis=self._basis(phi), psi=self._basis(phi, normalise=False), xi=None,
            dt=self.dt_, alpha=self.alpha, beta=self.beta_, tau=self.tau_,
        )  # fmt: skip
        self.weights_ = fit_weights(self.fit, problem, self.regularization)
        yd, _ = derivatives(demos, dt)
        self.anchor_ = anchor.mean(axis=0)
        self.y0_ = demos[:, 0, :].mean(axis=0)
        self.yd0_ = yd[:, 0, :].mean(axis=0)
        return self

    def forcing(self, phi: np.ndarray, *, amplitude: float = 1.0, weights: np.ndarray | None = None) -> np.ndarray:
        """The forcing term at phases ``phi``, shape (len(phi), n_channels)."""
        w = self.weights_ if weights is None else weights
        return amplitude * (self._basis(np.asarray(phi)) @ w)

    def frames_for(
        self, tau: float | None, n_frames: int | None, cycles: float | None, dt: float | None = None
    ) -> tuple[float, int]:
        """``(speed, n_frames)``: ``tau`` slows the cycle; length from frames, cycles or the demonstration."""
        dt = self.dt_ if dt is None else float(dt)
        speed = 1.0 if tau is None else float(tau)
        if not np.isfinite(speed) or speed <= 0:
            raise ConfigError(f"tau must be a positive number, got {tau!r}")
        if n_frames is not None and cycles is not None:
            raise ConfigError("give a number of frames or of cycles, not both")
        if cycles is not None:
            if cycles <= 0:
                raise ConfigError(f"cycles must be positive, got {cycles!r}")
            n_frames = int(round(cycles * self.period_ * speed / dt)) + 1
        if n_frames is None:
            n_frames = int(round((self.n_frames_ - 1) * self.dt_ * speed / dt)) + 1
        if n_frames < 2:
            raise ConfigError(f"a rollout needs at least 2 frames, got {n_frames}")
        return speed, int(n_frames)

    def rollout(
        self,
        *,
        n_frames: int | None = None,
        cycles: float | None = None,
        tau: float | None = None,
        y0: np.ndarray | None = None,
        yd0: np.ndarray | None = None,
        goal: np.ndarray | None = None,
        amplitude: float = 1.0,
        weights: np.ndarray | None = None,
        dt: float | None = None,
    ) -> np.ndarray:
        """Generate any number of frames or cycles, shape (n_frames, n_channels).

        ``tau`` scales the period (2: half the cadence); ``goal`` moves the
        anchor; ``dt`` is the output's frame interval (default the demonstrations').
        """
        if not self.fitted:
            raise ConfigError("the DMP is not fitted yet: call fit_demos first")
        dt = self.dt_ if dt is None else float(dt)
        speed, T = self.frames_for(tau, n_frames, cycles, dt)
        start = self.y0_ if y0 is None else np.asarray(y0, dtype=np.float64)
        vel = self.yd0_ / speed if yd0 is None else np.asarray(yd0, dtype=np.float64)
        g = self.anchor_ if goal is None else np.asarray(goal, dtype=np.float64)
        f = self.forcing(self.phase(T, speed, dt), amplitude=amplitude, weights=weights)
        return rollout(start, vel, g, f, dt=dt, alpha=self.alpha, beta=self.beta_, tau=self.tau_ * speed)
