"""Online reconstruction as a service: a tracker over a motion (``reconstruct --online``) or over lines of text (``stream``).

``reconstruct_to_file(..., online=True)`` (:mod:`.reconstruct`) writes what
:func:`reconstruct_online` fills.

:func:`reconstruct_online` is :func:`~mocapdmp.services.reconstruct.reconstruct`
with each output frame computed from the input frames up to it
(:class:`mocapdmp.models.online.SkeletonTracker`): the same declaration of
what is missing, the same result and scores, no resampling (the tracker
runs at the motion's own frame rate) and no contact constraints (they
solve the whole trial at once).

:func:`stream_frames` runs a tracker over lines of text, one frame a line,
and yields each filled frame as a line as soon as it is computed
(:class:`Output`), or a :class:`Skipped` line. A line is either

- whitespace-separated numbers, one per channel in :func:`stream_channels`
  order (``nan`` where a value is missing), or
- JSON: a list of numbers (``null`` or ``NaN`` where missing) in the same
  order, or an object ``{"channel": value, ...}`` naming any of the
  channels (those it leaves out, or gives as ``null``, are missing; the
  skeleton's other channels are ignored).

The filled frame comes back in the form it came in: numbers with six
decimals, a JSON list, or a JSON object of every channel. Blank lines and
lines starting with ``#`` are passed over (no frame). A malformed line
(the wrong count, a word that is not a number, an infinite value, a
channel the skeleton does not have) is a :class:`BadLine`: with
``on_bad="skip"`` it is reported (:class:`Skipped`) and its frame counts as
one with every value missing, so the tracker keeps time and the output
keeps one line per frame; with ``on_bad="stop"`` the error ends the stream.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.blas import one_blas_thread
from ..core.channels import resolve_channels
from ..core.errors import ConfigError, DataError
from ..core.motion import Motion
from ..models import Model
from ..models.online import SkeletonTracker
from ..models.reconstruction import DEFAULT_METHOD
from .missing import ReconstructResult, check_channels, declare, scored_result

ON_BAD = ("skip", "stop")
"""What :func:`stream_frames` does with a malformed line."""

def reconstruct_online(
    model: Model,
    motion: Motion,
    *,
    missing: Sequence[str] = (),
    frames: str | tuple[int, int] | None = None,
    method: str | None = None,
    options: Mapping[str, Any] | None = None,
    measure: bool = True,
) -> ReconstructResult:
    """Fill the missing channels of ``motion`` frame by frame, each output frame from the input frames up to it.

    Parameters are those of :func:`~mocapdmp.services.reconstruct.reconstruct`;
    ``method`` names a method whose online form runs
    (:data:`mocapdmp.models.online.ONLINE`; default ``latent``) and
    ``options`` are that online form's. ``measure=False`` leaves out the
    independent measures of the output (``measured``, what ``--json``
    reports; forward kinematics of every frame).
    """
    name = DEFAULT_METHOD if method is None else method
    check_channels(model, motion)
    (a, b), declared, observed = declare(motion, missing, frames)
    cols = [motion.channels.index(c) for c in declared]
    truth = motion.values[a:b][:, cols].copy()
    modelled = [motion.channels.index(c) for c in model.source_channels if c in motion.channels]
    if not observed[:, modelled].any():
        raise DataError(f"every modelled value of {motion.name!r} is missing: there is nothing to reconstruct from")
    label = motion.label if motion.label in model.movements else None
    notes = [f"online: each frame filled from the frames up to it ({name}'s online form, at {motion.fps:g} fps)"]
    if observed.all():
        notes = ["nothing is missing: the motion is returned as it came in"]
        out = motion.values.copy()
    else:
        tracker = SkeletonTracker(model, motion.channels, label=label, method=name, options=options, fps=motion.fps)
        with one_blas_thread():
            out = tracker.run(np.where(observed, motion.values, np.nan), observed)
        notes.extend(tracker.tracker.notes)
        unknown = [motion.channels[i] for i in np.flatnonzero(~np.isfinite(out).all(axis=0))]
        if unknown:
            raise DataError(f"channel {unknown[0]} is missing and the model knows nothing about it")
        others = [i for i, c in enumerate(motion.channels) if c not in set(model.source_channels) and not observed[:, i].all()]
        if others:
            notes.append(f"{len(others)} non-modelled channels filled with the training values")
    return scored_result(model, motion, out, method=name, declared=declared, frames=(a, b), observed=observed,
                         truth=truth, notes=notes, measure=measure)  # fmt: skip


# --- streams ----------------------------------------------------------------------------------------


class BadLine(DataError):
    """A line of a stream that is not a frame (its number and what was expected)."""


@dataclass(frozen=True)
class Output:
    """A filled frame, as the line to write (no newline)."""

    line: str
    frame: int


@dataclass(frozen=True)
class Skipped:
    """A malformed line whose frame counted as missing (``on_bad="skip"``); its filled frame follows as an :class:`Output`."""

    message: str


def stream_channels(model: Model) -> tuple[str, ...]:
    """The channels of a stream's frame, in order: the skeleton channels the model reads and writes."""
    return model.source_channels


class FrameReader:
    """Lines of text to frames of ``channels`` (see the module docstring for the forms a line may take)."""

    def __init__(self, channels: Sequence[str], known: Iterable[str] = ()) -> None:
        self.channels = tuple(channels)
        self.index = {c: i for i, c in enumerate(self.channels)}
        self.known = set(known) | set(self.channels)

    def parse(self, line: str, number: int) -> tuple[np.ndarray, str]:
        """``(values (C,), form)`` of one line (``form``: ``text``, ``list`` or ``object``); NaN where missing."""
        text = line.strip()
        C = len(self.channels)
        if text[:1] in ("[", "{"):
            try:
                data = json.loads(text)
            except json.JSONDecodeError as exc:
                raise BadLine(f"line {number}: not valid JSON ({exc.msg})") from None
            except RecursionError:
                raise BadLine(f"line {number}: JSON nested too deep") from None
            if isinstance(data, list):
                if len(data) != C:
                    raise BadLine(f"line {number}: expected a list of {C} values (the model's channels), got {len(data)}")
                return np.array([self._number(v, number, i) for i, v in enumerate(data)]), "list"
            if isinstance(data, dict):
                values = np.full(C, np.nan)
                for key, v in data.items():
                    if key in self.index:
                        values[self.index[key]] = self._number(v, number, key)
                    elif key not in self.known:
                        raise BadLine(f"line {number}: {str(key)[:80]!r} is not a channel of the model's skeleton")
                return values, "object"
            raise BadLine(f"line {number}: expected a JSON list or object, got {type(data).__name__}")
        words = text.split()
        if len(words) != C:
            raise BadLine(f"line {number}: expected {C} numbers (the model's channels; nan where missing), got {len(words)}")
        values = np.empty(C)
        for i, w in enumerate(words):
            try:
                v = float(w)
            except ValueError:
                raise BadLine(f"line {number}: value {i + 1} ({w[:40]!r}) is not a number") from None
            if math.isinf(v):
                raise BadLine(f"line {number}: value {i + 1} is infinite")
            values[i] = v
        return values, "text"

    @staticmethod
    def _number(v: object, number: int, where: object) -> float:
        if v is None:
            return math.nan
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise BadLine(f"line {number}: value {where!r} is {type(v).__name__}, not a number or null")
        v = float(v)
        if math.isinf(v):
            raise BadLine(f"line {number}: value {where!r} is infinite")
        return v

    def format(self, values: np.ndarray, form: str) -> str:
        """A filled frame as a line in ``form``."""
        if form == "text":
            return " ".join(f"{v:.6f}" for v in values)
        rounded = [round(float(v), 6) for v in values]
        if form == "list":
            return json.dumps(rounded, allow_nan=False)
        return json.dumps(dict(zip(self.channels, rounded)), allow_nan=False)


def stream_tracker(
    model: Model,
    *,
    label: str | None = None,
    method: str | None = None,
    options: Mapping[str, Any] | None = None,
    fps: float | None = None,
) -> SkeletonTracker:
    """The tracker :func:`stream_frames` runs: on :func:`stream_channels`, at ``fps`` (default the model's)."""
    return SkeletonTracker(model, stream_channels(model), label=label, method=method or DEFAULT_METHOD, options=options,
                           fps=fps)  # fmt: skip


def stream_frames(
    tracker: SkeletonTracker,
    lines: Iterable[str],
    *,
    missing: Sequence[str] = (),
    on_bad: str = "skip",
) -> Iterator[Output | Skipped]:
    """Each frame line of ``lines`` filled, as soon as it is read (see the module docstring).

    ``missing`` names channels (bones, channels, groups) whose values are
    ignored: they are filled in every frame. Raises :class:`BadLine` on a
    malformed line with ``on_bad="stop"``.
    """
    if on_bad not in ON_BAD:
        raise ConfigError(f"on_bad must be one of {', '.join(ON_BAD)}, got {on_bad!r}")
    model = tracker.tracker.model
    channels = tracker.columns
    reader = FrameReader(channels, model.skeleton.channels)
    keep = np.ones(len(channels), dtype=bool)
    if missing:
        for c in resolve_channels(list(missing), model.skeleton):
            if c in reader.index:
                keep[reader.index[c]] = False
    with one_blas_thread():
        yield from _stream(tracker, reader, keep, lines, on_bad)


def _stream(
    tracker: SkeletonTracker, reader: FrameReader, keep: np.ndarray, lines: Iterable[str], on_bad: str
) -> Iterator[Output | Skipped]:
    channels = tracker.columns
    frame = 0
    form = "text"  # a skipped line's frame is written as the line before it was
    for number, line in enumerate(lines, start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            values, form = reader.parse(line, number)
        except BadLine as exc:
            if on_bad == "stop":
                raise
            yield Skipped(f"{exc} (skipped: the frame counts as missing)")
            values = np.full(len(channels), np.nan)
        filled = tracker.step(np.where(keep, values, np.nan))
        yield Output(reader.format(filled, form), frame)
        frame += 1
