"""Reconstruction: fill missing joints and gaps in a motion with a trained model.

This service resolves *what* is missing (names, frames, NaN gaps), hands
the model's view of the motion to a method of
:mod:`mocapdmp.models.reconstruction`, completes the channels the model
does not model, and reports the error where the input still held the truth.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from os import PathLike
from typing import Any

import numpy as np

from ..core.errors import DataError
from ..core.motion import Motion
from ..models import Model
from ..models import inference
from ..models.constraints import constrain_fill
from ..models.reconstruction import DEFAULT_METHOD, METHODS, method_class
from ..models.reconstruction.method import Method, model_view
from .missing import ReconstructResult, check_channels, declare, parse_frames, scored_result

__all__ = [
    "DEFAULT_METHOD", "METHODS", "PREDICT", "ReconstructResult", "parse_frames", "prediction_start", "reconstruct",
    "reconstruct_to_file",
]  # fmt: skip

PREDICT = "predict"
"""The method name reported when the model continues the first frames (:func:`mocapdmp.models.inference.predict`)."""


def prediction_start(observed: np.ndarray) -> int | None:
    """K if ``observed`` (T, C) is "every channel seen in frames 0..K-1, none from K on" (motion prediction), else None."""
    seen = observed.all(axis=1)
    unseen = ~observed.any(axis=1)
    k = int(np.argmin(seen)) if not seen.all() else observed.shape[0]
    if 1 <= k < observed.shape[0] and seen[:k].all() and unseen[k:].all():
        return k
    return None


def reconstruct(
    model: Model,
    motion: Motion,
    *,
    missing: Sequence[str] = (),
    frames: str | tuple[int, int] | None = None,
    method: str | None = None,
    options: Mapping[str, Any] | None = None,
    contacts: bool = False,
) -> ReconstructResult:
    """Fill the missing channels (and any NaN gaps) of ``motion`` with ``model``.

    Parameters
    ----------
    missing
        Bone names, channel names and groups missing (``rtibia``, ``right-leg``).
    frames
        Where they are missing: ``"A:B"`` or ``(a, b)``, 0-based half-open; default every frame.
    method
        A name of :data:`METHODS`. Default: when every modelled channel is missing
        from some frame K on and seen before it (motion prediction), the model
        continues the first K frames (:func:`mocapdmp.models.inference.predict`: the
        phase and anchor fitted to them; reported as ``predict``); otherwise
        :data:`DEFAULT_METHOD`.
    options
        The method's options by name (``{"prior": "5"}``; text or values).
    contacts
        Solve the filled channels for the feet, the floor and the joint limits
        in latent space (:func:`mocapdmp.models.constraints.constrain_fill`):
        off here, so that the methods' fills are measured as they are;
        :func:`reconstruct_to_file` (the command) turns it on.
    """
    auto = method is None and not options
    name = DEFAULT_METHOD if method is None else method
    solver = method_class(name).fit(model, options)
    check_channels(model, motion)
    (a, b), declared, observed = declare(motion, missing, frames)
    cols = [motion.channels.index(c) for c in declared]
    truth = motion.values[a:b][:, cols].copy()
    notes = ["nothing is missing: the motion is returned as it came in"] if observed.all() else []
    view = model_view(model, motion, observed)
    if not view.observed.any():
        raise DataError(f"every modelled value of {motion.name!r} is missing: there is nothing to reconstruct from")
    notes.extend(view.notes)
    filled = view.values
    if not view.observed.all():
        label = motion.label if motion.label in model.movements else None
        name, filled, more = _fill(model, solver, name, view.values, view.observed, label, predict=auto)
        notes.extend(more)
        if contacts:  # the feet, floor and limits of the filled channels, solved in latent space
            filled, more = constrain_fill(model, view.values, view.observed, filled, _others_at_model_rate(model, motion),
                                          model.fps, label)  # fmt: skip
            notes.extend(more)
    out = view.put_back(filled)
    notes.extend(_fill_unmodelled(model, motion, observed, out))
    return scored_result(model, motion, out, method=name, declared=declared, frames=(a, b), observed=observed,
                         truth=truth, notes=notes)  # fmt: skip


def _fill(
    model: Model, solver: Method, name: str, values: np.ndarray, observed: np.ndarray, label: str | None, *, predict: bool
) -> tuple[str, np.ndarray, list[str]]:
    """The model's channels (T, C) completed: ``(method name, values, notes)``.

    With ``predict`` (no method or options chosen) and the pattern of motion
    prediction (every channel seen up to frame K, none after), the model
    continues the first K frames (reported as :data:`PREDICT`); otherwise
    ``solver`` fills.
    """
    k = prediction_start(observed) if predict else None
    if k is not None:
        filled = inference.predict(model, values[:k], label, values.shape[0])
        notes = [f"every modelled channel is missing from frame {k} on: the model continues the first {k} frames"]
        name = PREDICT
    else:
        result = solver.fill(values, observed, 1.0 / model.fps, label=label)
        filled, notes = result.values, list(result.notes)
    if not np.isfinite(filled).all():
        raise DataError(f"method {name} left values unfilled")
    return name, filled, notes


def _others_at_model_rate(model: Model, motion: Motion) -> np.ndarray:
    """The motion's skeleton channels the model does not model (its root ...), at the model's frame rate (NaN where missing)."""
    from ..core.motion import resample_values, same_rate
    from ..models.constraints import other_channels

    cols = [motion.channels.index(c) for c in other_channels(model)]
    values = motion.values[:, cols]
    if same_rate(motion.fps, model.fps):
        return values
    n = int(round((motion.n_frames - 1) * model.fps / motion.fps)) + 1
    return resample_values(values, n) if np.isfinite(values).all() else np.full((n, len(cols)), np.nan)


def _fill_unmodelled(model: Model, motion: Motion, observed: np.ndarray, out: np.ndarray) -> list[str]:
    """Missing channels the model does not model (root, near-constant bones) take the training values, in place."""
    modelled = set(model.source_channels)
    idx = [i for i, c in enumerate(motion.channels) if c not in modelled and not observed[:, i].all()]
    if not idx:
        return []
    label = motion.label if motion.label in model.movements else None
    fills = [model.movements[label].fill] if label else [mv.fill for mv in model.movements.values()]
    fill = np.mean(fills, axis=0)
    for i in idx:
        c = motion.channels[i]
        if c not in model.fill_channels:
            raise DataError(f"channel {c} is missing and the model knows nothing about it")
        out[~observed[:, i], i] = fill[model.fill_channels.index(c)]
    return [f"{len(idx)} non-modelled channels filled with the training values"]


def reconstruct_to_file(
    model: Model,
    motion: Motion,
    out: str | PathLike[str],
    *,
    force: bool = False,
    name: str | None = None,
    contacts: bool = True,
    dynamics: bool = False,
    online: bool = False,
    **kwargs: Any,
) -> ReconstructResult:
    """:func:`reconstruct` (with ``contacts`` on by default) and write the complete motion (AMC, BVH or dataset file).

    ``online``: :func:`mocapdmp.services.online.reconstruct_online` instead,
    each frame filled from the frames up to it (``contacts`` does not apply).
    Nothing is written on error.
    """
    from .outputs import check_motion_output, check_output_format, write_motion_output

    path = check_motion_output(out)
    check_output_format(path, motion)
    if online:
        from .online import reconstruct_online

        result = reconstruct_online(model, motion, **kwargs)
    else:
        result = reconstruct(model, motion, contacts=contacts, **kwargs)
    m = result.motion.replace(name=name or f"{motion.name}-reconstructed")
    if dynamics:  # the inverse dynamics of the motion to be written (services.dynamics); an error writes nothing
        from .dynamics import dynamics_report

        labels = [m.label] if m.label in model.movements else list(model.labels)
        result = replace(result, dynamics=dynamics_report(model, m, labels))
    written = write_motion_output(m, path, force=force)
    return replace(result, motion=m, path=written)
