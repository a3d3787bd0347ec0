"""A DMP one frame at a time: its goal and its tempo may change between any two steps.

The batch rollouts (:mod:`.system`) take the whole input at once. A
controller, or the online tracker of :mod:`mocapdmp.models.online`, learns
the goal and the pace as the movement goes. :class:`Stepper` integrates
the same transformation system frame by frame with the same exact
first-order-hold step::

    x_{k+1} = A(tau_k) x_k + b0(tau_k) v_k + b1(tau_k) v_{k+1},   v_k = alpha beta g_k + f(phase_k)

where ``tau_k`` is the system's time scale during step ``k`` and ``g_k``
the goal at frame ``k``: a goal changed before step ``k`` holds from frame
``k + 1`` on (the input ramps between the two frames, as every input
does), a tempo changed before step ``k`` times that step and every later
one. The phase moves with the tempo: a discrete DMP's canonical phase
``s_{k+1} = s_k exp(-alpha_s dt / tau_k)``, a rhythmic DMP's
``phi_{k+1} = phi_k + dt / tau_k``. The state ``(y, yd)`` carries over a
change unchanged (a body keeps its velocity when its plan changes).

When nothing changes, ``n`` steps give the batch rollout's frames
(``DiscreteDMP.rollout``, ``RhythmicDMP.rollout``) to rounding error
(tests/dmp/test_step.py, 1e-10); with a moving goal and a changing tempo
they match an independent integration of the ODE (scipy's ``solve_ivp``).

The step's coefficients come in closed form (:func:`step_transition`:
the critically damped or any other second-order system's matrix
exponential and its two input integrals, no ``expm``), so a tempo that
changes every frame costs microseconds per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import ConfigError
from .discrete import DiscreteDMP
from .rhythmic import RhythmicDMP
from .system import Transition, check_gains

DMP = DiscreteDMP | RhythmicDMP


def step_transition(alpha: float, beta: float, tau: float, dt: float) -> Transition:
    """The exact first-order-hold step of ``tau^2 ydd = alpha (beta (g - y) - tau yd) + f`` for one ``dt``, in closed form.

    Equal to :func:`mocapdmp.dmp.system.transition` (which uses ``expm``) to
    rounding error. With ``M = [[0, 1], [-k, -c]]`` (``k = alpha beta / tau^2``,
    ``c = alpha / tau``), ``a = -c / 2`` and ``mu^2 = c^2 / 4 - k``::

        A  = exp(M dt) = e^{a dt} (C I + S (M - a I)),  C = cosh(mu dt), S = sinh(mu dt) / mu
        g0 = M^-1 (A - I) n,   g1 = g0 - M^-1 A n + M^-1 g0 / dt,   n = (0, 1 / tau^2)
        b0 = g0 - g1,          b1 = g1

    (``cos`` and ``sin`` when ``mu^2 < 0``; a series when ``mu dt`` is near 0,
    as it is for the default critical damping ``beta = alpha / 4``).
    """
    for name, value in (("alpha", alpha), ("beta", beta), ("tau", tau), ("dt", dt)):
        if not (value > 0 and math.isfinite(value)):
            check_gains(alpha, beta, tau, dt)  # the one message for a bad gain
    k = alpha * beta / (tau * tau)
    c = alpha / tau
    mu2 = 0.25 * c * c - k
    x = mu2 * dt * dt
    if abs(x) < 1e-4:  # the series of cosh and sinh / mu, to well below rounding error
        C = 1.0 + x / 2.0 + x * x / 24.0 + x**3 / 720.0
        S = dt * (1.0 + x / 6.0 + x * x / 120.0 + x**3 / 5040.0)
    elif x > 0:
        m = math.sqrt(mu2)
        C, S = math.cosh(m * dt), math.sinh(m * dt) / m
    else:
        w = math.sqrt(-mu2)
        C, S = math.cos(w * dt), math.sin(w * dt) / w
    e = math.exp(-0.5 * c * dt)
    a00, a01, a10, a11 = e * (C + 0.5 * c * S), e * S, -e * S * k, e * (C - 0.5 * c * S)
    n1 = 1.0 / (tau * tau)
    # M^-1 = [[-c / k, -1 / k], [1, 0]]; (A - I) n = (a01 n1, (a11 - 1) n1); A n = (a01 n1, a11 n1)
    u0, u1 = a01 * n1, (a11 - 1.0) * n1
    g00, g01 = (-c * u0 - u1) / k, u0
    w0, w1 = a01 * n1, a11 * n1
    h0, h1 = (-c * w0 - w1) / k, w0
    q0, q1 = (-c * g00 - g01) / k, g00
    g10, g11 = g00 - h0 + q0 / dt, g01 - h1 + q1 / dt
    A = np.array([[a00, a01], [a10, a11]])
    return Transition(A=A, b0=np.array([g00 - g10, g01 - g11]), b1=np.array([g10, g11]))


def step_state(
    y: np.ndarray, yd: np.ndarray, v0: np.ndarray, v1: np.ndarray, tr: Transition
) -> tuple[np.ndarray, np.ndarray]:
    """One step ``x_{k+1} = A x_k + b0 v_k + b1 v_{k+1}`` of positions and velocities (..., C) with inputs ``v`` (..., C)."""
    A, b0, b1 = tr.A, tr.b0, tr.b1
    return (
        A[0, 0] * y + A[0, 1] * yd + b0[0] * v0 + b1[0] * v1,
        A[1, 0] * y + A[1, 1] * yd + b0[1] * v0 + b1[1] * v1,
    )


@dataclass
class Stepper:
    """A fitted DMP run one frame at a time (see the module docstring).

    Make one with :meth:`start`; each :meth:`step` moves one frame of ``dt``
    and may change the goal (a rhythmic DMP's anchor) and the temporal
    scaling ``tau`` (as in the rollouts: 2 is twice as slow) first.

    Attributes
    ----------
    dmp : DiscreteDMP or RhythmicDMP
    dt : float
    y, yd : ndarray, shape (C,)
        The state at the current frame.
    phase : float
        A discrete DMP's canonical phase ``s`` (1 at the start), a rhythmic one's ``phi`` (radians).
    goal : ndarray, shape (C,)
        The goal (anchor) at the current frame.
    tau : float
        The current temporal scaling.
    frame : int
        Steps taken.
    """

    dmp: DMP
    dt: float
    y: np.ndarray
    yd: np.ndarray
    phase: float
    goal: np.ndarray
    tau: float
    weights: np.ndarray | None = field(default=None, repr=False)
    start_position: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    frame: int = 0
    _v: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]

    @classmethod
    def start(
        cls,
        dmp: DMP,
        *,
        y0: np.ndarray | None = None,
        yd0: np.ndarray | None = None,
        goal: np.ndarray | None = None,
        tau: float | None = None,
        dt: float | None = None,
        phase: float | None = None,
        weights: np.ndarray | None = None,
        origin: np.ndarray | None = None,
    ) -> Stepper:
        """A stepper at frame 0, with the defaults of the DMP's ``rollout`` (its start, goal, ``dt``; ``tau`` 1).

        ``phase``: a rhythmic DMP's start phase (default 0), a discrete DMP's
        canonical phase (default 1, the start of the movement). ``origin``:
        the start position a discrete DMP's scaled forcing term refers to,
        ``s (g - origin)`` (default ``y0``; give the movement's own start when
        stepping on from the middle of it).
        """
        if not dmp.fitted:
            raise ConfigError("the DMP is not fitted yet: call fit_demos first")
        tau = 1.0 if tau is None else _positive_tau(tau)
        rhythmic = isinstance(dmp, RhythmicDMP)
        start = np.array(dmp.y0_ if y0 is None else y0, dtype=np.float64)
        vel = np.array(dmp.yd0_ / tau if yd0 is None else yd0, dtype=np.float64)
        g = np.array((dmp.anchor_ if rhythmic else dmp.goal_) if goal is None else goal, dtype=np.float64)  # type: ignore[union-attr]
        s = (0.0 if rhythmic else 1.0) if phase is None else float(phase)
        out = cls(dmp=dmp, dt=float(dmp.dt_ if dt is None else dt), y=start, yd=vel, phase=s, goal=g, tau=tau,
                  weights=None if weights is None else np.asarray(weights, dtype=np.float64),
                  start_position=start.copy() if origin is None else np.array(origin, dtype=np.float64))  # fmt: skip
        if out.dt <= 0 or not np.isfinite(out.dt):
            raise ConfigError(f"dt must be a positive number, got {out.dt!r}")
        out._v = out._input(out.phase, out.goal)
        return out

    @property
    def rhythmic(self) -> bool:
        return isinstance(self.dmp, RhythmicDMP)

    @property
    def system_tau(self) -> float:
        """The transformation system's ``tau`` now: ``tau`` for a discrete DMP, ``tau * period / (2 pi)`` for a rhythmic one."""
        return self.tau * self.dmp.tau_ if isinstance(self.dmp, RhythmicDMP) else self.tau

    def forcing(self, phase: float, goal: np.ndarray) -> np.ndarray:
        """The forcing term at one phase (C,), with ``goal`` for a discrete DMP's scaled form."""
        p = np.array([phase])
        if isinstance(self.dmp, RhythmicDMP):
            return self.dmp.forcing(p, weights=self.weights)[0]
        return self.dmp.forcing(p, goal=goal, y0=self.start_position, weights=self.weights)[0]

    def _input(self, phase: float, goal: np.ndarray) -> np.ndarray:
        return self.dmp.alpha * self.dmp.beta_ * goal + self.forcing(phase, goal)

    def next_phase(self, tau: float | None = None) -> float:
        """The phase one step on at the temporal scaling ``tau`` (default the current one)."""
        tau = self.tau if tau is None else _positive_tau(tau)
        if isinstance(self.dmp, RhythmicDMP):
            return self.phase + self.dt / (tau * self.dmp.tau_)
        return self.phase * math.exp(-self.dmp.alpha_s * self.dt / tau)

    def step(self, *, goal: np.ndarray | None = None, tau: float | None = None) -> np.ndarray:
        """Move one frame on; ``goal`` holds from the new frame on, ``tau`` times this step and the next ones.

        Returns the position at the new frame, shape (C,).
        """
        if tau is not None:
            self.tau = _positive_tau(tau)
        if goal is not None:
            goal = np.asarray(goal, dtype=np.float64)
            if goal.shape != self.goal.shape:
                raise ConfigError(f"the goal must have shape {self.goal.shape}, got {goal.shape}")
            self.goal = goal.copy()
        phase = self.next_phase()
        v1 = self._input(phase, self.goal)
        tr = step_transition(self.dmp.alpha, self.dmp.beta_, self.system_tau, self.dt)
        self.y, self.yd = step_state(self.y, self.yd, self._v, v1, tr)
        self._v, self.phase = v1, phase
        self.frame += 1
        return self.y

    def run(self, n: int, **changes: object) -> np.ndarray:
        """``n`` more frames (n, C), with the current goal and tempo (or ``goal``, ``tau`` changed first)."""
        if n < 0:
            raise ConfigError(f"the number of frames must be at least 0, got {n}")
        out = np.empty((int(n), self.y.size))
        for i in range(int(n)):
            out[i] = self.step(**changes) if i == 0 else self.step()  # type: ignore[arg-type]
        return out


def _positive_tau(tau: float) -> float:
    tau = float(tau)
    if not math.isfinite(tau) or tau <= 0:
        raise ConfigError(f"tau must be a positive number, got {tau!r}")
    return tau
