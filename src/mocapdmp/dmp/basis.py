"""Phase variables and basis functions.

Discrete DMPs use the canonical system ``tau sd = -alpha_s s`` (``s`` from 1
towards 0) and Gaussians ``psi_i(s) = exp(-h_i (s - c_i)^2)`` with centres
spread evenly in time, ``c = exp(-alpha_s linspace(0, T, N) / tau)``.
Rhythmic DMPs use the phase ``tau phid = 1`` and von Mises functions
``psi_i(phi) = exp(h (cos(phi - c_i) - 1))`` with centres spread evenly over
one cycle.

Width rules (:data:`WIDTH_RULES`):

``spacing`` (default)
    From the spacing of neighbouring centres: neighbours cross at half
    height, ``h_i = 4 ln 2 / (c_{i+1} - c_i)^2`` (the last uses the previous
    spacing). Each basis covers its own stretch of the movement evenly.
``research``
    ``h_i = N / c_i``, as in the research this project starts from. Its
    bases grow far wider than their spacing late in the movement (where
    ``c_i`` is small), which makes the fit ill-conditioned.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..core.errors import ConfigError, UnknownNameError


def canonical_phase(n_frames: int, dt: float, *, alpha_s: float = 1.0, tau: float = 1.0) -> np.ndarray:
    """The phase ``s`` at every frame, shape (n_frames,): ``s(t) = exp(-alpha_s t / tau)``."""
    t = np.arange(int(n_frames)) * float(dt)
    return np.exp(-alpha_s * t / tau)


def gaussian_centres(n_bases: int, duration: float, *, alpha_s: float = 1.0, tau: float = 1.0) -> np.ndarray:
    """Centres evenly spaced in time over ``duration`` seconds, shape (n_bases,)."""
    if n_bases < 1:
        raise ConfigError(f"the number of basis functions must be at least 1, got {n_bases}")
    return np.exp(-alpha_s * np.linspace(0.0, float(duration), int(n_bases)) / tau)


def _spacing_widths(centres: np.ndarray) -> np.ndarray:
    if centres.size == 1:
        return np.array([1.0])
    d = np.abs(np.diff(centres))
    d = np.append(d, d[-1])
    return 4.0 * np.log(2.0) / d**2


def _research_widths(centres: np.ndarray) -> np.ndarray:
    return centres.size / centres


WIDTH_RULES: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "spacing": _spacing_widths,
    "research": _research_widths,
}


def gaussian_widths(centres: np.ndarray, rule: str = "spacing") -> np.ndarray:
    """Widths ``h`` for the centres by a rule of :data:`WIDTH_RULES`, shape (n_bases,)."""
    try:
        return WIDTH_RULES[rule](np.asarray(centres, dtype=np.float64))
    except KeyError:
        raise UnknownNameError("width rule", rule, WIDTH_RULES) from None


def gaussian_basis(s: np.ndarray, centres: np.ndarray, widths: np.ndarray, *, normalise: bool = True) -> np.ndarray:
    """Gaussian basis activations, shape (n_frames, n_bases).

    With ``normalise`` each row sums to one (``psi_i / sum_j psi_j``), the form
    the forcing term uses.
    """
    s = np.asarray(s, dtype=np.float64)[:, None]
    psi = np.exp(-widths * (s - centres) ** 2)
    if not normalise:
        return psi
    total = psi.sum(axis=1, keepdims=True)
    # far outside every basis the sum underflows: fall back to the nearest basis
    tiny = total[:, 0] < 1e-300
    if tiny.any():
        nearest = np.argmin(np.abs(s[tiny] - centres), axis=1)
        psi[tiny] = 0.0
        psi[np.flatnonzero(tiny), nearest] = 1.0
        total[tiny] = 1.0
    return psi / total


def von_mises_centres(n_bases: int) -> np.ndarray:
    """Centres evenly spaced over one cycle, ``2 pi k / N``, shape (n_bases,)."""
    if n_bases < 1:
        raise ConfigError(f"the number of basis functions must be at least 1, got {n_bases}")
    return np.linspace(0.0, 2.0 * np.pi, int(n_bases), endpoint=False)


def von_mises_width(n_bases: int, rule: str = "spacing") -> float:
    """The concentration ``h`` shared by all von Mises bases.

    ``spacing``: neighbours cross at half height, ``h = ln 2 / (1 - cos(pi / N))``;
    ``research``: ``h = N``.
    """
    if rule == "spacing":
        return float(np.log(2.0) / (1.0 - np.cos(np.pi / n_bases))) if n_bases > 1 else 1.0
    if rule == "research":
        return float(n_bases)
    raise UnknownNameError("width rule", rule, WIDTH_RULES)


def von_mises_basis(phi: np.ndarray, centres: np.ndarray, h: float, *, normalise: bool = True) -> np.ndarray:
    """Von Mises activations on the phase ``phi`` (radians), shape (n_frames, n_bases)."""
    phi = np.asarray(phi, dtype=np.float64)[:, None]
    psi = np.exp(h * (np.cos(phi - centres) - 1.0))
    if not normalise:
        return psi
    return psi / psi.sum(axis=1, keepdims=True)


def fourier_design(n_frames: int, dt: float, period: float, harmonics: int) -> np.ndarray:
    """Columns ``1, cos(k w t), sin(k w t)`` for ``k = 1..harmonics``, ``w = 2 pi / period``.

    Returns
    -------
    ndarray, shape (n_frames, 2 harmonics + 1)
    """
    t = np.arange(int(n_frames)) * float(dt)
    k = np.arange(1, int(harmonics) + 1)
    w = 2.0 * np.pi / float(period)
    return np.concatenate([np.ones((t.size, 1)), np.cos(np.outer(t, w * k)), np.sin(np.outer(t, w * k))], axis=1)
