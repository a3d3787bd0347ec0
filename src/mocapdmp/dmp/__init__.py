r"""Dynamic movement primitives in numpy: the reference implementation.

Notation (used throughout mocapdmp)
-----------------------------------
y, yd, ydd : position, velocity, acceleration of one channel (degrees, /s, /s^2)
g          : goal (discrete DMP: the demonstration's last frame) or anchor (rhythmic)
y0, yd0    : start state (the demonstration is already moving at its first frame)
tau        : temporal scaling (tau = 2 runs twice as slow)
s          : phase of the canonical system, ``tau sd = -alpha_s s``, s0 = 1
phi        : phase of the rhythmic oscillator, ``tau phid = 1``
psi_i, w_i : basis functions and their weights
f(s)       : forcing term ``sum_i psi_i(s) w_i / sum_i psi_i(s)``
             (optionally times ``s (g - y0)``, Ijspeert et al. 2013)

Transformation system::

    tau^2 ydd = alpha (beta (g - y) - tau yd) + f(s),   alpha = 10, beta = alpha / 4

Rhythmic movements: :func:`align_phases` puts demonstrations that start
anywhere in their cycle on one phase, :func:`phase_of_state` finds a pose's
phase on a limit cycle, and :mod:`.distribution` holds the distribution over
a movement's parameters, conditioning on observed frames and sampling.

:class:`Stepper` (:mod:`.step`) runs a DMP one frame at a time, its goal
and tempo free to change between steps.

Everything numeric is a pure function (:mod:`.basis`, :mod:`.fit`,
:mod:`.system`, :mod:`.step`); :class:`DiscreteDMP` and :class:`RhythmicDMP` only hold
parameters and call them. Arrays are ``(T, C)`` (frames, channels) or
``(D, T, C)`` for several demonstrations; learned attributes end in ``_``.
"""

from .basis import (
    WIDTH_RULES,
    canonical_phase,
    fourier_design,
    gaussian_basis,
    gaussian_centres,
    gaussian_widths,
    von_mises_basis,
    von_mises_centres,
    von_mises_width,
)
from .discrete import DiscreteDMP
from .fit import DEFAULT_REGULARIZATION, FITS, FitProblem, derivatives, fit_weights, ridge_solve, target_force
from .rhythmic import RhythmicDMP, align_phases, estimate_period, phase_of_state
from .state import dmp_from_state, dmp_state
from .step import Stepper, step_transition
from .system import RolloutOperator, drive, rollout_loop, rollout_matrix, rollout_operator, rollout_varying, transition

__all__ = [
    "DEFAULT_REGULARIZATION",
    "FITS",
    "WIDTH_RULES",
    "DiscreteDMP",
    "FitProblem",
    "RhythmicDMP",
    "RolloutOperator",
    "Stepper",
    "align_phases",
    "canonical_phase",
    "derivatives",
    "dmp_from_state",
    "dmp_state",
    "drive",
    "estimate_period",
    "fit_weights",
    "fourier_design",
    "gaussian_basis",
    "gaussian_centres",
    "gaussian_widths",
    "phase_of_state",
    "ridge_solve",
    "rollout_loop",
    "rollout_matrix",
    "rollout_operator",
    "rollout_varying",
    "step_transition",
    "target_force",
    "transition",
    "von_mises_basis",
    "von_mises_centres",
    "von_mises_width",
]
