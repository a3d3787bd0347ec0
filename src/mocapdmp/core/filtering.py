"""Zero-phase Butterworth low-pass filtering, in numpy and one LAPACK call.

The resampler's anti-alias filter (:func:`mocapdmp.core.motion.resample_values`)
is ``scipy.signal.filtfilt(*scipy.signal.butter(order, cutoff), x, padtype="odd")``;
importing ``scipy.signal`` takes most of a second, longer than a training
run of a short walk, so the two pieces are here:

:func:`butter_lowpass`
    The digital Butterworth design (analog prototype poles, pre-warped
    cut-off, bilinear transform), the coefficients ``scipy.signal.butter``
    gives.
:func:`filtfilt`
    Forward and backward passes of the IIR filter from the steady state of
    the edge value, on an odd extension of the signal. Each pass is the
    linear recursion ``sum_k a_k y[n-k] = sum_k b_k x[n-k]`` (plus the
    initial state in its first samples), a unit lower-triangular banded
    system, solved for every channel at once by LAPACK's ``dtbtrs``:
    forward substitution, the recursion itself.

tests/core/test_filtering.py holds both equal to scipy.signal's to 1e-12
(coefficients) and 1e-10 relative (filtered signals).
"""

from __future__ import annotations

import numpy as np


def butter_lowpass(order: int, cutoff: float) -> tuple[np.ndarray, np.ndarray]:
    """Digital Butterworth low-pass of ``order`` with ``cutoff`` a fraction of the Nyquist rate, 0 < cutoff < 1.

    Returns the transfer function's numerator and denominator ``(b, a)``,
    ``a[0] == 1``, as ``scipy.signal.butter(order, cutoff)``.
    """
    if not 0.0 < cutoff < 1.0:
        raise ValueError(f"cut-off must be between 0 and 1 (a fraction of Nyquist), got {cutoff}")
    fs = 2.0  # digital frequencies as fractions of Nyquist: a sampling rate of 2
    warped = 2.0 * fs * np.tan(np.pi * cutoff / fs)
    m = np.arange(-order + 1, order, 2)
    poles = -np.exp(1j * np.pi * m / (2 * order)) * warped  # the analog prototype's, scaled to the cut-off
    gain = warped**order
    # bilinear transform: s -> 2 fs (z - 1) / (z + 1); the zeros at infinity go to z = -1
    z_poles = (2.0 * fs + poles) / (2.0 * fs - poles)
    gain = gain * np.real(1.0 / np.prod(2.0 * fs - poles))
    b = gain * np.real(np.poly(-np.ones(order)))
    a = np.real(np.poly(z_poles))
    return b, a


def steady_state(b: np.ndarray, a: np.ndarray) -> np.ndarray:
    """The filter state (of the transposed direct form) after a step input of 1 has settled (``lfilter_zi``)."""
    n = len(a) - 1
    companion_t = np.zeros((n, n))
    companion_t[:, 0] = -a[1:]
    companion_t[np.arange(n - 1), np.arange(1, n)] = 1.0
    return np.linalg.solve(np.eye(n) - companion_t, b[1:] - a[1:] * b[0])


def lfilter(b: np.ndarray, a: np.ndarray, x: np.ndarray, zi: np.ndarray) -> np.ndarray:
    """The IIR filter ``(b, a)`` (``a[0] == 1``, ``len(b) == len(a)``) along axis 0 of ``x`` (T, M) from state ``zi`` (N, M)."""
    from scipy.linalg.lapack import dtbtrs  # scipy.linalg is loaded with the DMPs anyway; scipy.signal is not

    T = x.shape[0]
    n = len(a) - 1
    rhs = b[0] * x
    for k in range(1, n + 1):
        rhs[k:] += b[k] * x[:-k]
    rhs[: min(n, T)] += zi[: min(n, T)]
    band = np.empty((n + 1, T))
    band[:] = np.asarray(a, dtype=np.float64)[:, None]  # row k: a_k below the diagonal by k (LAPACK band storage)
    y, info = dtbtrs(band, rhs, uplo="L", trans="N", diag="U")
    if info != 0:  # a unit diagonal cannot be singular: only a malformed call gets here
        raise RuntimeError(f"dtbtrs failed (info {info})")
    return y


def filtfilt(b: np.ndarray, a: np.ndarray, x: np.ndarray, padlen: int) -> np.ndarray:
    """Zero-phase filtering along axis 0: ``scipy.signal.filtfilt(b, a, x, axis=0, padtype="odd", padlen=padlen)``."""
    x = np.asarray(x, dtype=np.float64)
    shape = x.shape
    flat = x.reshape(shape[0], -1)
    if not 0 <= padlen < shape[0]:
        raise ValueError(f"padlen {padlen} must be less than the {shape[0]} samples")
    if padlen:
        ext = np.concatenate([2 * flat[:1] - flat[padlen:0:-1], flat, 2 * flat[-1:] - flat[-2 : -padlen - 2 : -1]])
    else:
        ext = flat
    zi = steady_state(b, a)[:, None]
    y = lfilter(b, a, ext, zi * ext[0])
    y = lfilter(b, a, y[::-1].copy(), zi * y[-1])[::-1]
    if padlen:
        y = y[padlen:-padlen]
    return np.ascontiguousarray(y).reshape(shape)


__all__ = ["butter_lowpass", "filtfilt", "lfilter", "steady_state"]
