r"""Tempo: how a rhythmic movement's period goes with its shape, and with the length of a trial.

A slow walk is not a slowed-down walk: its steps are shorter, its knees
bend less. A phase-aligned rhythmic DMP keeps each demonstration's
parameters ``theta_d`` and period ``P_d`` (:mod:`.distribution`, whose
Gaussian puts ``theta = mean + U a``, ``a ~ N(0, I_r)``); :class:`Tempo`
adds the log period to that model,

.. math::

    \log P = \mu_P + \ell^\top a + \epsilon,\qquad \epsilon \sim N(0, s^2),

``ell`` by ridge regression of the demonstrations' log periods on their
coordinates ``a_d`` (:data:`RIDGE`: a handful of demonstrations cannot fit
more), ``s`` from its residuals. Choosing a period then picks a shape: the
posterior mean of ``a`` given ``log P`` (:meth:`Tempo.coordinates`),
``a^* = \ell (\log P - \mu_P) / (\ell^\top \ell + s^2)`` (no further than
:data:`REACH` from the mean shape: the demonstrations say nothing about
tempi far beyond their own); sampling draws ``a``
and then ``log P`` from their joint (:meth:`Tempo.draw`).

The length of a trial says its tempo when trials cover about the same
distance, as CMU's walks across the capture volume do (the assumption of a
time-normalised model such as a ProMP): the number of cycles a demonstration
holds, ``c_d = (T_d - 1) dt / P_d``, is then about the same in each, and a
trial of ``T`` frames has the period :meth:`Tempo.period_for_length`
``(T - 1) dt / exp(mean log c_d)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import ConfigError

RIDGE = 1.0
"""Ridge of the log period's regression on the distribution's coordinates (they are standard normal)."""
REACH = 1.5
"""How far (in standard deviations of the demonstrations' shapes) a chosen tempo may move the shape."""
PREFIX = "tempo_"


@dataclass(frozen=True)
class Tempo:
    """A movement's period against its shape coordinates, and its cycles per trial (see the module docstring).

    Attributes
    ----------
    loading : ndarray, shape (r,)
        ``ell``: the log period's slope on the distribution's coordinates ``a``.
    log_period : float
        ``mu_P``: the demonstrations' mean log period (seconds).
    resid : float
        ``s``: the residual standard deviation of the log period.
    log_cycles : float
        The mean log number of cycles per demonstration.
    log_cycles_std : float
        Their standard deviation.
    """

    loading: np.ndarray
    log_period: float
    resid: float
    log_cycles: float
    log_cycles_std: float

    @property
    def period(self) -> float:
        """The geometric mean period of the demonstrations, seconds."""
        return float(np.exp(self.log_period))

    @classmethod
    def fit(cls, coordinates: np.ndarray, periods: np.ndarray, lengths: np.ndarray, dt: float) -> Tempo:
        """From the demonstrations' coordinates (D, r), periods (D,) in seconds and lengths (D,) in frames at ``dt``."""
        a = np.asarray(coordinates, dtype=np.float64)
        P = np.asarray(periods, dtype=np.float64)
        n = np.asarray(lengths, dtype=np.float64)
        if a.ndim != 2 or P.shape != (a.shape[0],) or n.shape != P.shape or not (P > 0).all() or not (n > 1).all():
            raise ConfigError(f"tempo needs (D, r) coordinates and D positive periods and lengths, got {a.shape}, "
                              f"{P.shape}, {n.shape}")  # fmt: skip
        y = np.log(P)
        mu = float(y.mean())
        r = a.shape[1]
        loading = np.linalg.solve(a.T @ a + RIDGE * np.eye(r), a.T @ (y - mu)) if r else np.zeros(0)
        res = y - mu - a @ loading
        dof = max(len(y) - 1, 1)
        resid = float(np.sqrt(np.sum(res**2) / dof)) if len(y) > 1 else 0.0
        cycles = np.log((n - 1) * dt / P)
        return cls(loading=loading, log_period=mu, resid=max(resid, 1e-6), log_cycles=float(cycles.mean()),
                   log_cycles_std=float(cycles.std(ddof=1)) if len(cycles) > 1 else 0.0)  # fmt: skip

    def period_for_length(self, n_frames: int, dt: float) -> float:
        """The period (s) of a trial of ``n_frames`` at ``dt``, if it holds the demonstrations' number of cycles."""
        if n_frames < 2:
            raise ConfigError(f"a trial's length gives its tempo from 2 frames on, got {n_frames}")
        return float((n_frames - 1) * dt / np.exp(self.log_cycles))

    def coordinates(self, period: float) -> np.ndarray:
        """The posterior mean of the shape coordinates ``a`` (r,) given the period (s), at most :data:`REACH` long.

        Beyond the demonstrations' own tempi the line says nothing: a period
        far from theirs keeps the shape of the nearest one they support
        (``|a| <= REACH``, about the spread of the demonstrations themselves).
        """
        if not period > 0:
            raise ConfigError(f"a period must be positive, got {period}")
        ell = self.loading
        a = ell * (np.log(period) - self.log_period) / (float(ell @ ell) + self.resid**2)
        norm = float(np.linalg.norm(a))
        return a * (REACH / norm) if norm > REACH else a

    def draw_period(self, a: np.ndarray, rng: np.random.Generator) -> float:
        """A period (s) for shape coordinates ``a``: from the log period's conditional given them."""
        return float(np.exp(self.log_period + float(self.loading @ a) + self.resid * rng.standard_normal()))

    # -- as data (checkpoints) ------------------------------------------------------------
    def state(self) -> tuple[dict[str, np.ndarray], dict[str, float]]:
        arrays = {f"{PREFIX}loading": np.asarray(self.loading, dtype=np.float64)}
        attrs = {f"{PREFIX}log_period": self.log_period, f"{PREFIX}resid": self.resid,
                 f"{PREFIX}log_cycles": self.log_cycles, f"{PREFIX}log_cycles_std": self.log_cycles_std}  # fmt: skip
        return arrays, attrs

    @classmethod
    def from_state(cls, arrays: dict[str, np.ndarray], attrs: dict) -> Tempo | None:
        """The tempo :meth:`state` stored, or None where there is none (older files)."""
        if f"{PREFIX}loading" not in arrays:
            return None
        loading = np.asarray(arrays[f"{PREFIX}loading"], dtype=np.float64)
        values = [float(attrs[f"{PREFIX}{k}"]) for k in ("log_period", "resid", "log_cycles", "log_cycles_std")]
        if loading.ndim != 1 or not np.isfinite(loading).all() or not np.isfinite(values).all() or values[1] <= 0:
            raise ConfigError("tempo arrays do not fit: a finite loading vector and a positive residual are needed")
        return cls(loading, *values)
