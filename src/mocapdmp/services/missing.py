"""What a reconstruction declares missing, and how well it filled it: shared by the offline and online services.

:func:`declare` turns ``--missing`` and ``--frames`` into a mask of observed
entries; :func:`score` compares the filled values with the input's where it
still held the truth; :class:`ReconstructResult` carries both, with the
motion.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.channels import resolve_channels
from ..core.errors import ConfigError, SkeletonMismatchError
from ..core.motion import Motion
from ..core.skeleton import is_rotation
from ..models import Model
from ..models.rootmotion import DERIVED

__all__ = ["ReconstructResult", "check_channels", "declare", "parse_frames", "score", "scored_result"]


def parse_frames(text: str | None, n_frames: int) -> tuple[int, int]:
    """``A:B`` (0-based, half-open like a Python slice; either end may be left out) to ``(a, b)``."""
    if text is None:
        return 0, n_frames
    if ":" not in text:
        raise ConfigError(f"--frames {text!r}: expected A:B, 0-based and half-open (63:125 is the 64th to the 125th frame)")
    a_text, _, b_text = text.partition(":")
    try:
        a = int(a_text) if a_text.strip() else 0
        b = int(b_text) if b_text.strip() else n_frames
    except ValueError:
        raise ConfigError(f"--frames {text!r}: A and B must be whole numbers") from None
    if a < 0:
        a += n_frames
    if b < 0:
        b += n_frames
    if not 0 <= a < b <= n_frames:
        raise ConfigError(f"--frames {text!r}: expected 0 <= A < B <= {n_frames} (the motion has {n_frames} frames)")
    return a, b


@dataclass(frozen=True)
class ReconstructResult:
    """A reconstructed motion and, where the input still held the truth, its error.

    Attributes
    ----------
    motion : Motion
        The complete motion: observed values as they came in, missing ones filled.
    method : str
    missing : tuple of str
        The channels declared missing (``--missing``).
    frames : (int, int)
        Where they were missing (half-open).
    n_filled : int
        How many values were filled (declared missing and NaN gaps).
    rmse : dict of str to float, or None
        Per-channel RMSE over the declared-missing part, if the input held
        its true values: degrees for angles, the skeleton's length unit for
        translations (see :attr:`units`).
    mean_rmse_deg : float or None
        RMS over all declared-missing angle values (degrees).
    units : dict of str to str
        ``deg`` or ``length`` for each channel of ``rmse``.
    notes : tuple of str
    """

    motion: Motion
    method: str
    missing: tuple[str, ...]
    frames: tuple[int, int]
    n_filled: int
    rmse: dict[str, float] | None
    mean_rmse_deg: float | None
    units: dict[str, str]
    notes: tuple[str, ...] = ()
    path: Path | None = None
    measured: dict[str, Any] | None = None
    """The output from outside the constraints (:mod:`mocapdmp.core.measures`) beside its movement's training trials."""
    dynamics: Any = None
    """:class:`mocapdmp.services.dynamics.DynamicsReport` of the written motion, where asked for."""

    @property
    def rmse_deg(self) -> dict[str, float] | None:
        """The per-channel RMSE of the angle channels (degrees)."""
        return None if self.rmse is None else {c: v for c, v in self.rmse.items() if self.units[c] == "deg"}

    def to_json(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "missing": list(self.missing),
            "frames": list(self.frames),
            "filled": self.n_filled,
            "rmse_deg": self.rmse_deg,
            "rmse_length": None if self.rmse is None else {c: v for c, v in self.rmse.items() if self.units[c] == "length"},
            "mean_rmse_deg": self.mean_rmse_deg,
            "measured": self.measured,
            "out": None if self.path is None else str(self.path),
            **({"dynamics": self.dynamics.to_json()} if self.dynamics is not None else {}),
        }


def declare(
    motion: Motion, missing: Sequence[str], frames: str | tuple[int, int] | None
) -> tuple[tuple[int, int], tuple[str, ...], np.ndarray]:
    """What is missing: the frames ``(a, b)``, the declared channels, and which entries (T, C) are observed.

    An entry is missing where it is declared missing or NaN.
    """
    n = motion.n_frames
    a, b = frames if isinstance(frames, tuple) else parse_frames(frames, n)
    if not 0 <= a < b <= n:
        raise ConfigError(f"frames {a}:{b} are outside the motion's {n} frames")
    declared = resolve_channels(list(missing), motion.skeleton, among=motion.channels) if missing else ()
    observed = np.isfinite(motion.values)
    observed[a:b, [motion.channels.index(c) for c in declared]] = False
    return (a, b), tuple(declared), observed


def check_channels(model: Model, motion: Motion) -> None:
    """Refuse a motion on another skeleton, or one without every channel the model reads."""
    if not motion.skeleton.same_structure(model.skeleton):
        raise SkeletonMismatchError(f"motion {motion.name!r} is not on the model's skeleton (bones or dof differ)")
    absent = [c for c in model.source_channels if c not in motion.channels and c not in DERIVED]
    if absent:
        raise SkeletonMismatchError(
            f"motion {motion.name!r} lacks {len(absent)} of the model's channels (e.g. {', '.join(absent[:4])})"
        )


def score(
    filled: np.ndarray, truth: np.ndarray, channels: Sequence[str], units: Mapping[str, str], angle_unit: str
) -> tuple[dict[str, float] | None, float | None]:
    """Per-channel RMSE of ``filled`` against ``truth`` (n, len(channels)), and the RMS over the angle channels.

    Angles are compared modulo a whole turn and reported in degrees (``angle_unit``
    ``deg`` or ``rad``: the skeleton's); translations in the skeleton's length
    unit. ``(None, None)`` when nothing was declared missing or the truth has gaps;
    the mean is None when no angle channel is among them.
    """
    if not channels or not np.isfinite(truth).all():
        return None, None
    rot = np.array([units[c] == "deg" for c in channels])
    turn = 360.0 if angle_unit == "deg" else 2 * np.pi
    err = filled - truth
    off = rot & (np.abs(err) > turn / 2)  # an angle a whole turn away is the same angle (BVH angles wrap)
    err[off] = (err[off] + turn / 2) % turn - turn / 2
    if angle_unit == "rad":
        err[:, rot] = np.degrees(err[:, rot])
    rmse = {c: float(v) for c, v in zip(channels, np.sqrt(np.mean(err**2, axis=0)))}
    mean = float(np.sqrt(np.mean(err[:, rot] ** 2))) if rot.any() else None
    return rmse, mean


def scored_result(
    model: Model, motion: Motion, out: np.ndarray, *, method: str, declared: Sequence[str], frames: tuple[int, int],
    observed: np.ndarray, truth: np.ndarray, notes: Sequence[str], measure: bool = True,
) -> ReconstructResult:  # fmt: skip
    """The result of filling ``motion`` to ``out`` (every skeleton channel): scored where the input held ``truth``.

    ``truth`` is the input's values of the ``declared`` channels over
    ``frames``; ``measure`` (where ``out`` is complete) adds the independent
    measures of the output (:func:`mocapdmp.models.pipeline.measured_json`).
    """
    a, b = frames
    measured = None
    if measure and np.isfinite(out).all():
        from ..models.pipeline import measured_json

        done = motion.replace(values=out)
        measured = measured_json(model, done, done, [motion.label] if motion.label in model.movements else model.labels)
    cols = [motion.channels.index(c) for c in declared]
    units = {c: "deg" if is_rotation(c) else "length" for c in declared}
    rmse, mean = score(out[a:b][:, cols], truth, declared, units, motion.skeleton.units.angle)
    return ReconstructResult(
        motion=motion.replace(values=out, source=None, source_sha256=None), method=method, missing=tuple(declared),
        frames=(a, b), n_filled=int((~observed).sum()), rmse=rmse, mean_rmse_deg=mean, units=units, notes=tuple(notes),
        measured=measured,
    )  # fmt: skip
