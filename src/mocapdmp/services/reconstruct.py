"""Reconstruction: fill missing joints and gaps in a motion with a trained model."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from ..core.channels import resolve_channels
from ..core.errors import ConfigError, DataError, SkeletonMismatchError, UnknownNameError
from ..core.motion import Motion, resample_values
from ..models import Model
from ..models.data import model_values
from ..models.rootmotion import DERIVED
from ..models.impute import fill_interp, fill_mean, fill_nearest, fill_pca
from ..models.reconstruction import reconstruct_dae, reconstruct_latent

DEFAULT_METHOD = "latent"


def _needs_frames(model: Model) -> np.ndarray:
    if model.training_frames is None:
        raise DataError("the checkpoint holds no training frames (needed by the nearest, pca and mean baselines)")
    return np.asarray(model.training_frames)


def _interp(model: Model, values: np.ndarray, observed: np.ndarray, dt: float, notes: list[str]) -> np.ndarray:
    filled, held = fill_interp(values, observed)
    if held:
        notes.append(f"interp: {held} missing values before the first or after the last observed frame hold that frame's value")
    return filled


METHODS: dict[str, Callable[[Model, np.ndarray, np.ndarray, float, list[str]], np.ndarray]] = {
    "latent": lambda m, v, o, dt, n: reconstruct_latent(m, v, o, dt),
    "dae": lambda m, v, o, dt, n: reconstruct_dae(m, v, o, dt),
    "nearest": lambda m, v, o, dt, n: fill_nearest(v, o, _needs_frames(m)),
    "pca": lambda m, v, o, dt, n: fill_pca(v, o, _needs_frames(m)),
    "mean": lambda m, v, o, dt, n: fill_mean(v, o, _needs_frames(m)),
    "interp": _interp,
}
"""Reconstruction methods by name (``--method``)."""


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
    rmse_deg : dict of str to float, or None
        Per-channel RMSE over the declared-missing part, if the input held its true values.
    mean_rmse_deg : float or None
        RMS over all declared-missing values.
    notes : tuple of str
    """

    motion: Motion
    method: str
    missing: tuple[str, ...]
    frames: tuple[int, int]
    n_filled: int
    rmse_deg: dict[str, float] | None
    mean_rmse_deg: float | None
    notes: tuple[str, ...] = ()
    path: Path | None = None

    def to_json(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "missing": list(self.missing),
            "frames": list(self.frames),
            "filled": self.n_filled,
            "rmse_deg": self.rmse_deg,
            "mean_rmse_deg": self.mean_rmse_deg,
            "out": None if self.path is None else str(self.path),
        }


def _bridge(values: np.ndarray) -> np.ndarray:
    """Values with NaN gaps linearly bridged per channel (for resampling only)."""
    out = values.copy()
    t = np.arange(values.shape[0])
    for j in range(values.shape[1]):
        ok = np.isfinite(values[:, j])
        if ok.any() and not ok.all():
            out[~ok, j] = np.interp(t[~ok], t[ok], values[ok, j])
        elif not ok.any():
            out[:, j] = 0.0
    return out


def _resample_pair(values: np.ndarray, observed: np.ndarray, n_out: int) -> tuple[np.ndarray, np.ndarray]:
    v = resample_values(_bridge(values), n_out)
    src = np.linspace(0, values.shape[0] - 1, n_out)
    nearest = np.clip(np.round(src).astype(int), 0, values.shape[0] - 1)
    return v, observed[nearest]


def reconstruct(
    model: Model,
    motion: Motion,
    *,
    missing: Sequence[str] = (),
    frames: str | tuple[int, int] | None = None,
    method: str = DEFAULT_METHOD,
) -> ReconstructResult:
    """Fill the missing channels (and any NaN gaps) of ``motion`` with ``model``.

    Parameters
    ----------
    missing
        Bone names, channel names and groups missing (``rtibia``, ``right-leg``).
    frames
        Where they are missing: ``"A:B"`` or ``(a, b)``, 0-based half-open; default every frame.
    method
        A name of :data:`METHODS`.
    """
    if method not in METHODS:
        raise UnknownNameError("method", method, METHODS)
    if not motion.skeleton.same_structure(model.skeleton):
        raise SkeletonMismatchError(f"motion {motion.name!r} is not on the model's skeleton (bones or dof differ)")
    absent = [c for c in model.channels if c not in motion.channels and c not in DERIVED]
    if absent:
        raise SkeletonMismatchError(
            f"motion {motion.name!r} lacks {len(absent)} of the model's channels (e.g. {', '.join(absent[:4])})"
        )
    n = motion.n_frames
    a, b = frames if isinstance(frames, tuple) else parse_frames(frames, n)
    if not 0 <= a < b <= n:
        raise ConfigError(f"frames {a}:{b} are outside the motion's {n} frames")
    declared = resolve_channels(list(missing), motion.skeleton, among=motion.channels) if missing else ()
    notes: list[str] = []

    values = np.array(motion.values, dtype=np.float64)
    observed = np.isfinite(values)
    cols = [motion.channels.index(c) for c in declared]
    truth = values[a:b][:, cols].copy() if cols else np.zeros((b - a, 0))
    observed[a:b, cols] = False
    values[~observed] = np.nan
    if observed.all():
        notes.append("nothing is missing: the motion is returned as it came in")

    plain = [j for j, c in enumerate(model.channels) if c not in DERIVED]
    model_idx = [motion.channels.index(model.channels[j]) for j in plain]
    obs_m = np.ones((n, len(model.channels)), dtype=bool)
    obs_m[:, plain] = observed[:, model_idx]
    derived = [j for j, c in enumerate(model.channels) if c in DERIVED]
    if derived:  # root speeds and yaw rate are known where the root's translation and rotation are
        root_cols = [motion.channels.index(c) for c in ("root.TX", "root.TZ") if c in motion.channels]
        obs_m[:, derived] = observed[:, root_cols].all(axis=1, keepdims=True)
    if not obs_m.any():
        raise DataError(f"every modelled value of {motion.name!r} is missing: there is nothing to reconstruct from")
    vals_m = model_values(motion.replace(values=values), model.channels)
    filled_m = vals_m
    if not obs_m.all():
        mv_fps = model.fps
        dt = 1.0 / mv_fps
        if abs(motion.fps - mv_fps) > 1e-9 * mv_fps:
            n_model = int(round((n - 1) * mv_fps / motion.fps)) + 1
            notes.append(f"resampled {motion.name} from {motion.fps:g} to the model's {mv_fps:g} fps and back")
            rv, ro = _resample_pair(vals_m, obs_m, n_model)
            filled_model = METHODS[method](model, rv, ro, dt, notes)
            back = resample_values(filled_model, n)
            filled_m = np.where(obs_m, vals_m, back)
        else:
            filled_m = METHODS[method](model, vals_m, obs_m, dt, notes)
        if not np.isfinite(filled_m).all():
            raise DataError(f"method {method} left values unfilled")

    out = values.copy()
    out[:, model_idx] = np.where(obs_m[:, plain], values[:, model_idx], filled_m[:, plain])
    # missing channels the model does not model (root, near-constant bones): the stored values
    fill_idx = [i for i, c in enumerate(motion.channels) if c not in model.channels and not observed[:, i].all()]
    if fill_idx:
        label = motion.label if motion.label in model.movements else None
        fills = [model.movements[label].fill] if label else [mv.fill for mv in model.movements.values()]
        fill = np.mean(fills, axis=0)
        for i in fill_idx:
            c = motion.channels[i]
            if c in model.fill_channels:
                out[~observed[:, i], i] = fill[model.fill_channels.index(c)]
            else:
                raise DataError(f"channel {c} is missing and the model knows nothing about it")
        notes.append(f"{len(fill_idx)} non-modelled channels filled with the training values")
    n_filled = int((~observed).sum())
    rmse = None
    mean = None
    if cols and np.isfinite(truth).all():
        err = out[a:b][:, cols] - truth
        if motion.skeleton.units.angle == "rad":
            rot = np.array([c.split(".", 1)[1].lower() in ("rx", "ry", "rz") for c in declared])
            err[:, rot] = np.degrees(err[:, rot])
        rmse = {c: float(v) for c, v in zip(declared, np.sqrt(np.mean(err**2, axis=0)))}
        mean = float(np.sqrt(np.mean(err**2)))
    result_motion = motion.replace(values=out, name=motion.name, source=None, source_sha256=None)
    return ReconstructResult(
        motion=result_motion, method=method, missing=tuple(declared), frames=(a, b), n_filled=n_filled,
        rmse_deg=rmse, mean_rmse_deg=mean, notes=tuple(notes),
    )  # fmt: skip


def reconstruct_to_file(
    model: Model,
    motion: Motion,
    out: str | PathLike[str],
    *,
    force: bool = False,
    name: str | None = None,
    **kwargs: Any,
) -> ReconstructResult:
    """:func:`reconstruct` and write the complete motion (AMC or dataset file); nothing is written on error."""
    from dataclasses import replace

    from .outputs import check_motion_output, write_motion_output

    path = check_motion_output(out)
    result = reconstruct(model, motion, **kwargs)
    m = result.motion.replace(name=name or f"{motion.name}-reconstructed")
    written = write_motion_output(m, path, force=force)
    return replace(result, motion=m, path=written)
