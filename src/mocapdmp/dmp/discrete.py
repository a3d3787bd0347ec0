"""The discrete DMP: a point attractor with a learned forcing term."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.errors import ConfigError
from .basis import canonical_phase, gaussian_basis, gaussian_centres, gaussian_widths
from .fit import DEFAULT_REGULARIZATION, FitProblem, derivatives, fit_weights
from .system import rollout_loop, rollout_matrix

MATRIX_ROLLOUT_MAX_FRAMES = 2048
"""Longer rollouts use the step loop (the matrix grows with the square of the length)."""


def as_demos(y: np.ndarray) -> np.ndarray:
    """Demonstrations as an array of shape (D, T, C) from (T, C) or (D, T, C)."""
    y = np.asarray(y, dtype=np.float64)
    if y.ndim == 2:
        y = y[None]
    if y.ndim != 3:
        raise ConfigError(f"demonstrations must have shape (T, C) or (D, T, C), got {y.shape}")
    if not np.isfinite(y).all():
        raise ConfigError("demonstrations contain NaN or infinite values")
    return y


def rollout(y0, yd0, goal, force, *, dt, alpha, beta, tau=1.0, velocity=False):  # type: ignore[no-untyped-def]
    """Roll out with the matrix form where it is small enough, else the step loop."""
    fn = rollout_matrix if force.shape[-2] <= MATRIX_ROLLOUT_MAX_FRAMES else rollout_loop
    return fn(y0, yd0, goal, force, dt=dt, alpha=alpha, beta=beta, tau=tau, velocity=velocity)


@dataclass
class DiscreteDMP:
    """A discrete DMP per channel, all sharing one canonical system.

    Parameters
    ----------
    n_bases : int
        Gaussian basis functions per channel.
    alpha, beta : float
        Gains of ``tau^2 ydd = alpha (beta (g - y) - tau yd) + f``; ``beta``
        defaults to ``alpha / 4`` (critical damping).
    alpha_s : float
        Decay of the canonical system ``tau sd = -alpha_s s``.
    width : str
        Width rule (:data:`mocapdmp.dmp.basis.WIDTH_RULES`).
    fit : str
        Fit method (:data:`mocapdmp.dmp.fit.FITS`).
    scaled : bool
        Scale the forcing term by ``s (g - y0)`` (Ijspeert 2013). Off by
        default: walking channels often end where they start, where the
        scaled form cannot produce any motion.
    regularization : float
        Relative ridge regularisation.

    Attributes
    ----------
    weights_ : ndarray, shape (n_bases, n_channels)
    centres_, widths_ : ndarray, shape (n_bases,)
    goal_, y0_, yd0_ : ndarray, shape (n_channels,)
        Mean goal and start state of the demonstrations.
    dt_ : float
        Frame interval of the demonstrations (seconds).
    n_frames_ : int
        Their length; a rollout at ``tau = 1`` has this many frames.
    """

    n_bases: int = 40
    alpha: float = 10.0
    beta: float | None = None
    alpha_s: float = 1.0
    width: str = "spacing"
    fit: str = "rollout"
    scaled: bool = False
    regularization: float = DEFAULT_REGULARIZATION
    weights_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    centres_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    widths_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    goal_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    y0_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    yd0_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    dt_: float = 0.0
    n_frames_: int = 0

    @property
    def beta_(self) -> float:
        return self.alpha / 4.0 if self.beta is None else float(self.beta)

    @property
    def fitted(self) -> bool:
        return self.weights_ is not None

    def _basis(self, s: np.ndarray, normalise: bool = True) -> np.ndarray:
        return gaussian_basis(s, self.centres_, self.widths_, normalise=normalise)

    def setup(self, n_frames: int, dt: float) -> np.ndarray:
        """Fix the time grid and the bases for demonstrations of ``n_frames`` at ``dt``.

        Returns the normalised basis at every frame, shape (n_frames, n_bases)
        (what a DMP layer over these demonstrations uses).
        """
        if dt <= 0:
            raise ConfigError(f"dt must be positive, got {dt!r}")
        if n_frames < 3:
            raise ConfigError(f"a demonstration needs at least 3 frames, got {n_frames}")
        self.dt_, self.n_frames_ = float(dt), int(n_frames)
        self.centres_ = gaussian_centres(self.n_bases, (n_frames - 1) * dt, alpha_s=self.alpha_s)
        self.widths_ = gaussian_widths(self.centres_, self.width)
        return self._basis(canonical_phase(n_frames, dt, alpha_s=self.alpha_s))

    @property
    def system(self) -> dict[str, float | str]:
        """The settings a DMP layer needs: dt, alpha, beta, tau and the goal rule."""
        return {"dt": self.dt_, "alpha": self.alpha, "beta": self.beta_, "tau": 1.0, "goal": "last"}

    def fit_demos(self, y: np.ndarray, dt: float) -> DiscreteDMP:
        """Fit to one or several demonstrations of equal length.

        Parameters
        ----------
        y : array, shape (T, C) or (D, T, C)
        dt : float
            Frame interval in seconds (``1 / fps``).
        """
        demos = as_demos(y)
        D, T, C = demos.shape
        self.setup(T, dt)
        s = canonical_phase(T, dt, alpha_s=self.alpha_s)
        goal = demos[:, -1, :]
        xi = None
        if self.scaled:
            xi = s[None, :, None] * (goal - demos[:, 0, :])[:, None, :]
        problem = FitProblem(
            y=demos, goal=goal, basis=self._basis(s), psi=self._basis(s, normalise=False), xi=xi,
            dt=self.dt_, alpha=self.alpha, beta=self.beta_, tau=1.0,
        )  # fmt: skip
        self.weights_ = fit_weights(self.fit, problem, self.regularization)
        yd, _ = derivatives(demos, dt)
        self.goal_ = goal.mean(axis=0)
        self.y0_ = demos[:, 0, :].mean(axis=0)
        self.yd0_ = yd[:, 0, :].mean(axis=0)
        return self

    def forcing(self, s: np.ndarray, *, goal: np.ndarray | None = None, y0: np.ndarray | None = None,
                weights: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
        """The forcing term at phases ``s``, shape (len(s), n_channels)."""
        self._check_fitted()
        w = self.weights_ if weights is None else weights
        f = self._basis(np.asarray(s)) @ w
        if self.scaled:
            g = self.goal_ if goal is None else goal
            start = self.y0_ if y0 is None else y0
            f = f * np.asarray(s)[:, None] * (g - start)
        return f

    def frames_for(self, tau: float | None, n_frames: int | None, dt: float | None = None) -> tuple[float, int]:
        """``(tau, n_frames)`` from either (``tau``: slower above 1; ``n_frames``: a length) at step ``dt``."""
        self._check_fitted()
        dt = self.dt_ if dt is None else float(dt)
        if tau is not None and n_frames is not None:
            raise ConfigError("give tau or a number of frames, not both")
        duration = (self.n_frames_ - 1) * self.dt_
        if n_frames is not None:
            if n_frames < 2:
                raise ConfigError(f"a rollout needs at least 2 frames, got {n_frames}")
            return (n_frames - 1) * dt / duration, int(n_frames)
        tau = 1.0 if tau is None else float(tau)
        if not np.isfinite(tau) or tau <= 0:
            raise ConfigError(f"tau must be a positive number, got {tau!r}")
        return tau, int(round(duration * tau / dt)) + 1

    def rollout(
        self,
        *,
        n_frames: int | None = None,
        tau: float | None = None,
        y0: np.ndarray | None = None,
        yd0: np.ndarray | None = None,
        goal: np.ndarray | None = None,
        weights: np.ndarray | None = None,
        dt: float | None = None,
    ) -> np.ndarray:
        """Generate, shape (n_frames, n_channels).

        Parameters
        ----------
        n_frames, tau
            Length, or temporal scaling (``tau = 2``: twice as slow, twice the
            frames). Default: the demonstrations' duration.
        y0, yd0, goal : array, shape (n_channels,)
            Start state and goal; default the demonstrations' (mean) ones. The
            default start velocity is scaled by ``1 / tau``.
        weights : array, shape (n_bases, n_channels), optional
            Other forcing weights (e.g. a blend).
        dt : float, optional
            Frame interval of the output (default the demonstrations').
        """
        dt = self.dt_ if dt is None else float(dt)
        tau, T = self.frames_for(tau, n_frames, dt)
        start = self.y0_ if y0 is None else np.asarray(y0, dtype=np.float64)
        vel = self.yd0_ / tau if yd0 is None else np.asarray(yd0, dtype=np.float64)
        g = self.goal_ if goal is None else np.asarray(goal, dtype=np.float64)
        s = canonical_phase(T, dt, alpha_s=self.alpha_s, tau=tau)
        f = self.forcing(s, goal=g, y0=start, weights=weights)
        return rollout(start, vel, g, f, dt=dt, alpha=self.alpha, beta=self.beta_, tau=tau)

    def _check_fitted(self) -> None:
        if not self.fitted:
            raise ConfigError("the DMP is not fitted yet: call fit_demos first")
