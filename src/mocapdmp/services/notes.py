"""Notes on input that is accepted but looks wrong: a frame rate no human moves at, motions without a label.

Services return these as notes; only the CLI prints them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..core.motion import Motion

GAIT_CYCLE = (0.45, 2.5)
"""Seconds a human gait cycle (a stride, two steps) takes, from a sprint to a slow walk."""
TYPICAL_CYCLE = {"walk": 1.1, "run": 0.7}
"""A typical walking and running stride, seconds (CMU subject 35: 1.1 and 0.7 s)."""
RUN_STRIDE = 1.9
"""Metres: a stride longer than this is a run's (a walk's is 1.2 to 1.6 m; the stride length does not depend on the rate)."""
SPEEDS = {"walk": (0.5, 2.5), "run": (1.5, 10.0)}
"""m/s a person walks and runs at; a rate is doubted only where the speed is outside these too."""
STRIDE = (0.5, 3.5)
"""Metres a person travels in one gait cycle, from a shuffle to a fast run."""
FASTEST_HUMAN = 12.0
"""m/s: no one travels faster (a sprinter's top speed)."""
COMMON_RATES = (24.0, 25.0, 30.0, 48.0, 50.0, 60.0, 100.0, 120.0, 240.0)


def _likely_rate(rate: float) -> float:
    """``rate`` snapped to a common capture rate within 20%, else rounded."""
    near = min(COMMON_RATES, key=lambda r: abs(np.log(r / rate)))
    return near if abs(np.log(near / rate)) < np.log(1.2) else float(round(rate))


def _coarse_period(x: np.ndarray, fps: float, seconds: float = 20.0) -> float | None:
    """The lag (s) of the first clear autocorrelation peak of signals (T, C), or None: no repetition.

    The coarse step of :func:`mocapdmp.dmp.estimate_period` (summed
    autocorrelations of the standardised channels, the highest peak after
    the first zero crossing, within the first two thirds of the lags), over
    at most ``seconds`` of the motion and without its refinement, which a
    plausibility check does not need and which would load scipy.optimize
    into every import.
    """
    x = x[: max(4, int(seconds * fps))]
    T = x.shape[0]
    z = (x - x.mean(axis=0)) / np.where(x.std(axis=0) > 1e-12, x.std(axis=0), 1.0)
    n = 1 << int(np.ceil(np.log2(2 * T)))
    spec = np.fft.rfft(z, n=n, axis=0)
    ac = np.fft.irfft(spec * np.conj(spec), n=n, axis=0)[:T].sum(axis=1)
    if ac[0] <= 0:
        return None
    ac = ac / ac[0] * T / np.maximum(T - np.arange(T), 1)
    limit = max(3, int(T * 2 / 3))
    below = np.flatnonzero(ac[:limit] < 0)
    if not below.size:
        return None
    seg = ac[below[0] : limit]
    peaks = [i for i in range(1, len(seg) - 1) if seg[i] >= seg[i - 1] and seg[i] >= seg[i + 1]]
    if not peaks or max(seg[i] for i in peaks) < 0.2:
        return None
    top = max(seg[i] for i in peaks)
    return float((below[0] + next(i for i in peaks if seg[i] >= 0.9 * top)) / fps)


def _shortest_repeat(x: np.ndarray, period: float, fps: float, threshold: float = 0.6) -> float:
    """``period`` divided by the largest of 2, 3, 4 at whose lag the signals (T, C) still repeat (correlation >= threshold).

    An irregular walk's autocorrelation can peak at two or three strides
    rather than one.
    """
    z = (x - x.mean(axis=0)) / np.where(x.std(axis=0) > 1e-9, x.std(axis=0), 1.0)
    best = period
    for k in (2, 3, 4):
        lag = int(round(period * fps / k))
        if lag < 2 or lag >= len(z) - 2:
            continue
        r = float(np.mean(np.sum(z[:-lag] * z[lag:], axis=0) / np.maximum(
            np.sqrt(np.sum(z[:-lag] ** 2, axis=0) * np.sum(z[lag:] ** 2, axis=0)), 1e-12)))  # fmt: skip
        if r >= threshold:
            best = period / k
    return best


def rate_notes(motion: Motion) -> list[str]:
    """Notes where ``motion`` moves unlike a person at its frame rate, naming the rate that would be plausible.

    A motion whose legs repeat (:func:`_coarse_period` on the left thigh's
    and shank's rotations, but those that wrap) and that travels a person's stride per cycle
    (:data:`STRIDE`; a length, the same at any rate) has a gait cycle of
    that period; a human one takes :data:`GAIT_CYCLE` seconds. Outside it,
    and at a speed no one walks (or, for a run's stride, runs) at
    (:data:`SPEEDS`), the rate that gives a
    typical stride (:data:`TYPICAL_CYCLE`; a run where the stride, which does
    not depend on the rate, is longer than :data:`RUN_STRIDE`) is suggested.
    Any motion whose root travels faster than :data:`FASTEST_HUMAN` is noted
    too. An AMC file given 30 fps for its 120 makes a quarter-speed walk with
    a 4.4 s cycle: "is it 120 fps?".
    """
    from ..core.errors import MocapDmpError, UnknownNameError
    from ..core.naming import group_joints
    from ..core.skeleton import is_rotation, travel_channels
    sk = motion.skeleton
    fps = motion.fps
    seconds = (motion.n_frames - 1) / fps
    if motion.n_frames < 4 or seconds <= 0 or not np.isfinite(motion.values).all():
        return []
    travel = travel_channels(sk)
    up = "t" + sk.up_axis.lower()
    flat = [travel[a] for a in ("tx", "ty", "tz") if a in travel and a != up and travel[a] in motion.channels]
    speed = 0.0
    if flat:
        path = motion.select(flat).values * sk.metres_per_unit
        speed = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum() / seconds)
    cycle = None
    try:
        thigh, shank = group_joints("left-leg", sk)[:2]
        chans = [c for c in motion.channels if c.rsplit(".", 1)[0] in (thigh, shank) and is_rotation(c)]
        legs = motion.select(chans).values if chans else np.zeros((motion.n_frames, 0))
        legs = legs[:, np.abs(np.diff(legs, axis=0)).max(axis=0, initial=0.0) < 90.0]  # no channel that wraps
        found = _coarse_period(legs, fps) if legs.shape[1] else None
        cycle = None if found is None else _shortest_repeat(legs[: int(20 * fps)], found, fps)
    except (UnknownNameError, MocapDmpError):
        cycle = None  # legs unknown, or they do not repeat
    rate = f"at {fps:g} fps"
    name = f"{motion.name}:"
    # the stride's length does not depend on the rate: where it is not a person's, the period found is not a
    # stride (a multiple of one, in an irregular walk) or the motion does not travel, and says nothing of the rate
    stride = None if cycle is None else speed * cycle
    gait = "run" if stride is not None and stride > RUN_STRIDE else "walk"
    if (stride is not None and STRIDE[0] <= stride <= STRIDE[1] and not GAIT_CYCLE[0] <= cycle <= GAIT_CYCLE[1]
            and not SPEEDS[gait][0] <= speed <= SPEEDS[gait][1]):  # fmt: skip
        likely = _likely_rate(fps * cycle / TYPICAL_CYCLE[gait])
        pace = "slower" if cycle > GAIT_CYCLE[1] else "faster"
        return [f"{name} {rate} its legs repeat every {cycle:.2f} s and it travels at {speed:.2f} m/s, {pace} than a "
                f"person walks or runs (a stride takes {GAIT_CYCLE[0]:g} to {GAIT_CYCLE[1]:g} s): is it {likely:g} fps? "
                "(AMC files do not record their rate: give the right --fps)"]  # fmt: skip
    if speed > FASTEST_HUMAN:
        likely = _likely_rate(fps * speed / 1.3)
        return [f"{name} {rate} it travels at {speed:.1f} m/s, faster than anyone runs: is it {likely:g} fps? "
                "(AMC files do not record their rate: give the right --fps)"]  # fmt: skip
    return []


def unlabelled_note(motions: Sequence[Motion]) -> list[str]:
    """A note when motions have no label: a model trained on them calls their movement ``movement``."""
    from ..models.data import DEFAULT_LABEL

    bare = [m.name for m in motions if not m.label]
    if not bare:
        return []
    shown = ", ".join(bare[:3]) + (f" and {len(bare) - 3} more" if len(bare) > 3 else "")
    return [f"no label for {shown}: a model trained on them calls their movement {DEFAULT_LABEL!r} (give --label, "
            "e.g. --label walk)"]  # fmt: skip


def input_notes(motions: Sequence[Motion], *, unlabelled: bool = False) -> list[str]:
    """:func:`rate_notes` of every motion (and :func:`unlabelled_note` with ``unlabelled``), for the CLI to show."""
    notes = [n for m in motions for n in rate_notes(m)]
    return notes + (unlabelled_note(motions) if unlabelled else [])
