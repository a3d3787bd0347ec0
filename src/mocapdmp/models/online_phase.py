"""Phase and tempo online: where in its movement a stream of frames is, and how fast it goes, from the past alone.

:class:`PhaseTracker` follows one movement's phase through a stream of
frames, each seen once: a Kalman filter on ``(c, r)``, the position ``c``
in the movement in cycles (a rhythmic movement: ``phi / 2 pi``, wrapping;
a discrete one: progress from 0 at its start to 1 at its end) and its rate
``r`` in cycles per second. Each frame:

- predict: ``c <- c + r dt``, the covariance grown by a random walk of
  the phase (``phase_noise``, cycles^2 per second) and of the rate
  (``rate_noise``, cycles^2 per second^3);
- measure: the frame's nearest point of the movement's *template* (its
  limit cycle, or its rollout, decoded to the model's channels at ``M``
  phases), on the observed angle channels in degrees, searched within
  ``window`` cycles of the prediction (anywhere on the first frame),
  refined by a parabola through the best sample and its neighbours;
- correct: the (wrapped) innovation with measurement variance
  ``measurement_noise`` (cycles^2); the rate is kept within ``rate_range``
  times the movement's own.

Nothing after the current frame enters: the estimate at frame ``t`` is a
function of frames ``0..t``. The interface is small on purpose (issue 28
estimates tempo offline in :mod:`mocapdmp.models.inference`; the two meet
in :class:`PhaseEstimate`): build a tracker from a template, ``update`` it
with each frame (``advance`` when nothing was observed), read
``estimate``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..core.errors import ConfigError
from ..core.options import bounded

TWO_PI = 2.0 * math.pi

Offset = np.ndarray | Callable[[np.ndarray], np.ndarray]
"""What is added to a template: an array (M, C), or a function of template row indices giving those rows."""


@dataclass(frozen=True)
class PhaseEstimate:
    """Where a movement is and how fast it goes.

    Attributes
    ----------
    cycles : float
        Position in the movement in cycles: a rhythmic movement's phase over
        ``2 pi`` (unwrapped: it keeps counting), a discrete one's progress
        (0 at its start, 1 at its end).
    rate : float
        Cycles per second (a discrete movement: movements per second).
    periodic : bool
    """

    cycles: float
    rate: float
    periodic: bool

    @property
    def phase(self) -> float:
        """A rhythmic movement's phase in radians, in ``[0, 2 pi)``; a discrete one's progress."""
        return float(np.mod(TWO_PI * self.cycles, TWO_PI)) if self.periodic else self.cycles

    @property
    def period(self) -> float:
        """Seconds per cycle (per movement)."""
        return 1.0 / self.rate


@dataclass(frozen=True)
class PhaseOptions:
    """Settings of :class:`PhaseTracker` (see the module docstring); cycles and seconds.

    Attributes
    ----------
    phase_noise : float
        Random walk of the phase, cycles^2 per second.
    rate_noise : float
        Random walk of the rate, cycles^2 per second^3 (how fast the tempo may change).
    measurement_noise : float
        Variance of one frame's phase measurement, cycles^2.
    window : float
        How far from the prediction a measurement is searched, cycles.
    rate_min, rate_max : float
        The rate is kept within these multiples of the movement's own.
    """

    # chosen with the latent method's online form on the validation walks 35_31, 35_32 (benchmarks/online.py)
    # chosen with the latent method's online form on the validation walks (benchmarks/online.py --tune)
    phase_noise: float = bounded(2.5e-3, above=0)
    rate_noise: float = bounded(1.3e-4, above=0)
    measurement_noise: float = bounded(0.06, above=0)
    window: float = bounded(0.2, above=0, max=0.5)
    rate_min: float = bounded(0.6, above=0)
    rate_max: float = bounded(1.6, above=0)


class PhaseTracker:
    """The phase and rate of a movement followed frame by frame (see the module docstring).

    Parameters
    ----------
    template : array, shape (M, C)
        The movement at ``M`` evenly spaced positions: a rhythmic one's cycle at
        ``j / M`` cycles, a discrete one's rollout at ``j / (M - 1)``.
    weights : array, shape (C,)
        Per-channel weights of the squared distance (0 leaves a channel out).
    rate : float
        The movement's own rate, cycles per second.
    dt : float
        Seconds per frame of the stream.
    periodic : bool
    options : PhaseOptions, optional
    """

    def __init__(
        self,
        template: np.ndarray,
        weights: np.ndarray,
        rate: float,
        dt: float,
        *,
        periodic: bool,
        options: PhaseOptions | None = None,
    ) -> None:
        self.template = np.asarray(template, dtype=np.float64)
        self.weights = np.asarray(weights, dtype=np.float64)
        if self.template.ndim != 2 or self.template.shape[0] < 3 or self.weights.shape != (self.template.shape[1],):
            raise ConfigError(f"a phase template needs shape (M >= 3, C) and C weights, got {self.template.shape} "
                              f"and {self.weights.shape}")  # fmt: skip
        if not (rate > 0 and dt > 0 and math.isfinite(rate) and math.isfinite(dt)):
            raise ConfigError(f"rate and dt must be positive, got {rate!r} and {dt!r}")
        self.options = PhaseOptions() if options is None else options
        if self.options.rate_min >= self.options.rate_max:
            raise ConfigError("rate_min must be below rate_max")
        self.nominal, self.dt, self.periodic = float(rate), float(dt), bool(periodic)
        M = self.template.shape[0]
        self.grid = np.arange(M) / M if periodic else np.linspace(0.0, 1.0, M)
        self._all = np.arange(M)
        self._half = max(1, int(self.options.window * (M if periodic else M - 1)))
        self._window = np.arange(-self._half, self._half + 1)
        self.reset()

    def reset(self) -> None:
        """Forget every frame: the next :meth:`update` searches the whole template."""
        self.c = 0.0
        self.r = self.nominal
        self.p00 = self.p01 = self.p11 = 0.0  # the covariance of (c, r)
        self.locked = False

    @property
    def estimate(self) -> PhaseEstimate:
        return PhaseEstimate(cycles=self.c, rate=self.r, periodic=self.periodic)

    def position(self, cycles: float) -> float:
        """``cycles`` on the template's axis: modulo 1 for a periodic movement, clipped to [0, 1] for a discrete one."""
        return cycles % 1.0 if self.periodic else min(max(cycles, 0.0), 1.0)

    def measure(self, frame: np.ndarray, observed: np.ndarray, offset: Offset | None = None,
                around: float | None = None) -> float | None:  # fmt: skip
        """The template position (cycles) nearest the frame's observed channels; None when none of them is weighed.

        ``offset`` is added to the template (what the stream has shown beside
        the movement's own cycle): an array (M, C), or a function of template
        row indices giving those rows (n, C). ``around`` restricts the search
        to ``window`` cycles about a predicted position.
        """
        wm = self.weights * observed
        if not wm.any():
            return None
        x = np.where(observed, frame, 0.0)
        M = self.grid.size
        if around is None:
            rows = self._all
        else:
            centre = int(round(self.position(around) * (M if self.periodic else M - 1)))
            rows = (centre + self._window) % M if self.periodic else self._all[max(0, centre - self._half): centre + self._half + 1]
        u = self.template[rows] - x
        if offset is not None:
            u += offset(rows) if callable(offset) else offset[rows]
        d = (u * u) @ wm
        j = int(np.argmin(d))
        step = 1.0 / M if self.periodic else 1.0 / (M - 1)
        at = float(self.grid[rows[j]])
        if 0 < j < d.size - 1:
            a, b, c = d[j - 1], d[j], d[j + 1]
            den = a - 2.0 * b + c
            if den > 0:
                at += min(max(0.5 * (a - c) / den, -0.5), 0.5) * step
        return at % 1.0 if self.periodic else min(max(at, 0.0), 1.0)

    def advance(self) -> PhaseEstimate:
        """One frame on with nothing observed: the prediction alone."""
        if self.locked:
            self._predict()
        else:
            self.c += self.r * self.dt
        return self.estimate

    def _predict(self) -> None:
        """``(c, r) <- (c + r dt, r)``, ``P <- F P F^T + Q`` with ``F = [[1, dt], [0, 1]]`` (in scalars: 2 x 2)."""
        dt, o = self.dt, self.options
        self.c += self.r * dt
        p00, p01, p11 = self.p00, self.p01, self.p11
        self.p00 = p00 + 2.0 * dt * p01 + dt * dt * p11 + o.phase_noise * dt + o.rate_noise * dt**3 / 3.0
        self.p01 = p01 + dt * p11 + o.rate_noise * dt * dt / 2.0
        self.p11 = p11 + o.rate_noise * dt

    def update(self, frame: np.ndarray, observed: np.ndarray | None = None, *, offset: Offset | None = None) -> PhaseEstimate:
        """The estimate after one more frame (C,) (``observed``: which entries count; default the finite ones)."""
        frame = np.asarray(frame, dtype=np.float64)
        observed = np.isfinite(frame) if observed is None else np.asarray(observed, dtype=bool) & np.isfinite(frame)
        if not self.locked:
            found = self.measure(frame, observed, offset)
            if found is None:
                return self.advance()
            self.c, self.r, self.locked = found, self.nominal, True
            self.p00, self.p01, self.p11 = self.options.measurement_noise, 0.0, (0.15 * self.nominal) ** 2
            return self.estimate
        self._predict()
        found = self.measure(frame, observed, offset, around=self.c)
        if found is None:
            return self.estimate
        innovation = found - self.position(self.c)
        if self.periodic:
            innovation = (innovation + 0.5) % 1.0 - 0.5
        S = self.p00 + self.options.measurement_noise
        k0, k1 = self.p00 / S, self.p01 / S
        self.c += k0 * innovation
        self.r += k1 * innovation
        self.p00, self.p01, self.p11 = self.p00 - k0 * self.p00, self.p01 - k0 * self.p01, self.p11 - k1 * self.p01
        low, high = self.options.rate_min * self.nominal, self.options.rate_max * self.nominal
        self.r = min(max(self.r, low), high)
        if not self.periodic:
            self.c = min(max(self.c, 0.0), 1.0)
        return self.estimate

    def ahead(self, n: int) -> np.ndarray:
        """The positions (cycles) of the next ``n`` frames at the current rate, shape (n,)."""
        c = self.c + self.r * self.dt * np.arange(1, int(n) + 1)
        return c if self.periodic else np.minimum(c, 1.0)
