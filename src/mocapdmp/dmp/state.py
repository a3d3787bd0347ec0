"""DMPs as plain arrays and scalars, for checkpoints (no pickle).

A rhythmic DMP's per-demonstration fits (``demo_phases``, ``demo_periods``,
``demo_weights``, ``demo_anchors``, ``noise_cov``) are optional: checkpoints
written before they were kept load without them (every demonstration then
counts as starting at phase 0, and there is no distribution to sample).
"""

from __future__ import annotations

import numpy as np

from ..core.errors import FileFormatError
from .discrete import DiscreteDMP
from .rhythmic import RhythmicDMP

Scalar = int | float | str | bool

DEMO_ARRAYS = ("demo_phases", "demo_periods", "demo_weights", "demo_anchors", "noise_cov")
"""Optional arrays of a rhythmic DMP: its demonstrations' own fits."""


def dmp_state(dmp: DiscreteDMP | RhythmicDMP) -> tuple[dict[str, np.ndarray], dict[str, Scalar]]:
    """The learned arrays and the settings of a fitted DMP."""
    if isinstance(dmp, RhythmicDMP):
        arrays = {"weights": dmp.weights_, "centres": dmp.centres_, "goal": dmp.anchor_, "y0": dmp.y0_, "yd0": dmp.yd0_}
        for key in DEMO_ARRAYS:
            value = getattr(dmp, key + "_")
            if value is not None:
                arrays[key] = value
        attrs: dict[str, Scalar] = {
            "dmp": "rhythmic", "n_bases": dmp.n_bases, "alpha": dmp.alpha, "beta": dmp.beta_, "h": dmp.h_,
            "period": dmp.period_, "width": dmp.width, "fit": dmp.fit, "regularization": dmp.regularization,
            "demo_regularization": dmp.demo_regularization, "dt": dmp.dt_, "n_frames": dmp.n_frames_,
        }  # fmt: skip
        return arrays, attrs
    arrays = {
        "weights": dmp.weights_, "centres": dmp.centres_, "widths": dmp.widths_,
        "goal": dmp.goal_, "y0": dmp.y0_, "yd0": dmp.yd0_,
    }  # fmt: skip
    attrs = {
        "dmp": "discrete", "n_bases": dmp.n_bases, "alpha": dmp.alpha, "beta": dmp.beta_, "alpha_s": dmp.alpha_s,
        "width": dmp.width, "fit": dmp.fit, "scaled": bool(dmp.scaled), "regularization": dmp.regularization,
        "dt": dmp.dt_, "n_frames": dmp.n_frames_,
    }  # fmt: skip
    return arrays, attrs


def dmp_from_state(arrays: dict[str, np.ndarray], attrs: dict[str, Scalar]) -> DiscreteDMP | RhythmicDMP:
    """Rebuild a fitted DMP from :func:`dmp_state`'s output."""
    try:
        kind = attrs["dmp"]
        if kind == "rhythmic":
            r = RhythmicDMP(
                n_bases=int(attrs["n_bases"]), alpha=float(attrs["alpha"]), beta=float(attrs["beta"]),
                period=float(attrs["period"]), width=str(attrs["width"]), fit=str(attrs["fit"]),
                regularization=float(attrs["regularization"]),
            )  # fmt: skip
            r.weights_, r.centres_ = np.asarray(arrays["weights"]), np.asarray(arrays["centres"])
            r.anchor_, r.y0_, r.yd0_ = (np.asarray(arrays[k]) for k in ("goal", "y0", "yd0"))
            r.h_, r.period_ = float(attrs["h"]), float(attrs["period"])
            r.dt_, r.n_frames_ = float(attrs["dt"]), int(attrs["n_frames"])
            r.demo_regularization = float(attrs.get("demo_regularization", r.demo_regularization))
            _restore_demos(r, arrays)
            return r
        if kind == "discrete":
            d = DiscreteDMP(
                n_bases=int(attrs["n_bases"]), alpha=float(attrs["alpha"]), beta=float(attrs["beta"]),
                alpha_s=float(attrs["alpha_s"]), width=str(attrs["width"]), fit=str(attrs["fit"]),
                scaled=bool(attrs["scaled"]), regularization=float(attrs["regularization"]),
            )  # fmt: skip
            d.weights_, d.centres_, d.widths_ = (np.asarray(arrays[k]) for k in ("weights", "centres", "widths"))
            d.goal_, d.y0_, d.yd0_ = (np.asarray(arrays[k]) for k in ("goal", "y0", "yd0"))
            d.dt_, d.n_frames_ = float(attrs["dt"]), int(attrs["n_frames"])
            return d
    except KeyError as exc:
        raise FileFormatError(f"DMP state lacks {exc.args[0]!r}") from None
    raise FileFormatError(f"unknown DMP type {kind!r}; expected discrete or rhythmic")


def _restore_demos(r: RhythmicDMP, arrays: dict[str, np.ndarray]) -> None:
    """The per-demonstration fits, all or none, checked against each other and the DMP."""
    present = [k for k in DEMO_ARRAYS if k in arrays]
    if not present:
        return
    if len(present) != len(DEMO_ARRAYS):
        missing = [k for k in DEMO_ARRAYS if k not in arrays]
        raise FileFormatError(f"rhythmic DMP state has {present[0]!r} but lacks {missing[0]!r}")
    got = {k: np.asarray(arrays[k], dtype=np.float64) for k in DEMO_ARRAYS}
    D = got["demo_phases"].shape[0] if got["demo_phases"].ndim == 1 else -1
    N, C = r.weights_.shape
    expected = {
        "demo_phases": (D,), "demo_periods": (D,), "demo_weights": (D, N, C), "demo_anchors": (D, C), "noise_cov": (C, C),
    }  # fmt: skip
    for k, shape in expected.items():
        if D < 1 or got[k].shape != shape:
            raise FileFormatError(f"rhythmic DMP state: {k!r} should have shape {shape}, got {got[k].shape}")
    if not (got["demo_periods"] > 0).all():
        raise FileFormatError("rhythmic DMP state: 'demo_periods' should be positive")
    r.demo_phases_, r.demo_periods_ = got["demo_phases"], got["demo_periods"]
    r.demo_weights_, r.demo_anchors_, r.noise_cov_ = got["demo_weights"], got["demo_anchors"], got["noise_cov"]
