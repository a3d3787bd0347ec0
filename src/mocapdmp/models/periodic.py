"""Periodic movements: which labels get a rhythmic DMP, and each demonstration's phase and period.

A gait is periodic, and its recordings start anywhere in the cycle and at
slightly different cadences. With ``--dmp auto`` (the default) a movement
whose demonstrations repeat (:func:`mocapdmp.dmp.estimate_period` finds a
period in at least two and at least half of them; a clip too short to show
a cycle of its own takes their median) gets a rhythmic DMP, fitted to the demonstrations
at their own lengths, each at its own period and start phase
(:func:`mocapdmp.dmp.align_phases`, in joint space, before any encoding).
Every movement's phases share one gauge: phase 0 is where the fundamental
of one channel (the joint angle that swings most in all of them) peaks, so
the walk's phase 0 and the run's are the same point of the stride and
blends of them line up.

One demonstration is different: the forcing term is that demonstration,
which a discrete DMP reproduces far better (35_01: 0.3 against 2.2
degrees), and there are no start phases to align. So ``auto`` is
discrete throughout for a model whose every movement has one
demonstration; as soon as one movement has several, every movement that
repeats is rhythmic (so that they blend).

What a rhythmic movement keeps beside its DMP (:func:`movement_extras`):
the distribution of its demonstrations' parameters (for ``generate
--sample``), how far its own demonstrations leave the skeleton's joint
limits (the box samples must stay in) and the decoder's pull-back metric
(to compare latent frames as joint angles).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..core.errors import DataError
from ..core.skeleton import Skeleton, is_rotation
from ..dmp import DiscreteDMP, RhythmicDMP, align_phases, estimate_period
from ..dmp.distribution import WeightDistribution, demo_thetas, pullback_factor
from ..dmp.tempo import Tempo
from ..dmp.rhythmic import fundamentals
from .config import TrainConfig
from .data import LabelData, TrainingData


@dataclass(frozen=True)
class Rhythm:
    """A periodic movement's demonstrations: each one's period (s) and start phase (radians), and their frame interval."""

    periods: np.ndarray
    phases: np.ndarray
    dt: float


def label_rhythms(data: TrainingData, config: TrainConfig) -> dict[str, Rhythm | None]:
    """Each movement's :class:`Rhythm`, or None where its DMP is discrete (see the module docstring)."""
    out: dict[str, Rhythm | None] = {lab.label: None for lab in data.labels}
    if config.dmp_type == "discrete":
        return out
    if config.dmp_type == "auto" and all(len(lab.names) < 2 for lab in data.labels):
        # one demonstration per movement: a discrete DMP reproduces it (35_01: 0.3 against 2.2 degrees)
        return out
    found: dict[str, tuple[tuple[np.ndarray, ...], float, np.ndarray]] = {}
    for lab in data.labels:
        seqs, dt = (tuple(lab.sequences), 1.0 / data.fps) if lab.sequences else (tuple(lab.demos), lab.dt)
        periods: list[float | None] = []
        for y in seqs:
            if config.period is not None:
                periods.append(float(config.period))
                continue
            try:
                periods.append(estimate_period(y, dt))
            except DataError:
                periods.append(None)
        found_periods = [p for p in periods if p is not None]
        if None in periods and config.dmp_type != "rhythmic":
            # --dmp auto: a movement repeats when most of its demonstrations do (at least two); a clip too short
            # to show a cycle of its own (Bandai's 1-second walk_normal_002) takes their median period
            if len(found_periods) < max(2, (len(periods) + 1) // 2):
                continue  # it stays discrete
            periods = [float(np.median(found_periods)) if p is None else p for p in periods]
        if None in periods:
            # --dmp rhythmic: a demonstration without a period of its own takes the one of all of them together
            try:
                pooled = estimate_period(lab.demos, lab.dt)
            except DataError as exc:
                name = lab.names[periods.index(None)]
                raise DataError(f"--dmp rhythmic: motion {name!r} of {lab.label!r}: {exc.message}; give --period "
                                "or use --dmp auto") from None  # fmt: skip
            periods = [pooled if p is None else p for p in periods]
        found[lab.label] = (seqs, dt, np.array(periods, dtype=np.float64))
    if not found:
        return out
    gauge = gauge_channel(data.channels, [(s, dt, p) for s, dt, p in found.values()])
    for label, (seqs, dt, periods) in found.items():
        out[label] = Rhythm(periods=periods, phases=align_phases(seqs, dt, periods, gauge=gauge), dt=dt)
    return out


def gauge_channel(channels: tuple[str, ...], labels: list[tuple[tuple[np.ndarray, ...], float, np.ndarray]]) -> int:
    """The angle channel whose fundamental swings most in every periodic movement (largest smallest mean amplitude)."""
    amps = np.stack([np.abs(fundamentals(seqs, dt, periods)).mean(axis=0) for seqs, dt, periods in labels])
    rot = np.array([is_rotation(c) for c in channels])
    score = np.where(rot, amps.min(axis=0), -np.inf) if rot.any() else amps.min(axis=0)
    return int(np.argmax(score))


def make_dmp(config: TrainConfig, rhythmic: bool) -> DiscreteDMP | RhythmicDMP:
    """An unfitted DMP (discrete or rhythmic) with the config's settings."""
    if rhythmic:
        return RhythmicDMP(
            n_bases=config.bases(True), alpha=config.alpha, period=config.period, width=config.width,
            fit=config.fit, regularization=config.regularization,
        )  # fmt: skip
    return DiscreteDMP(
        n_bases=config.bases(False), alpha=config.alpha, width=config.width, fit=config.fit,
        scaled=config.scaled, regularization=config.regularization,
    )  # fmt: skip


def fit_dmp(
    config: TrainConfig, lab: LabelData, encode: Callable[[np.ndarray], np.ndarray], rhythm: Rhythm | None
) -> DiscreteDMP | RhythmicDMP:
    """A movement's DMP fitted in the model's space (``encode``): phase-aligned rhythmic, or discrete on ``demos``."""
    if rhythm is None:
        return make_dmp(config, False).fit_demos(encode(lab.demos), lab.dt)
    seqs = lab.sequences if lab.sequences else tuple(lab.demos)
    dmp = make_dmp(config, True)
    assert isinstance(dmp, RhythmicDMP)
    return dmp.fit_demos([encode(y) for y in seqs], rhythm.dt, phases=rhythm.phases, periods=rhythm.periods)


CODED_ROTATION = ("vx", "vy", "vz")
"""Suffixes of a BVH model's coded rotation channels (rotation vectors, in degrees: :mod:`mocapdmp.models.data`)."""


def angle_weights(channels: tuple[str, ...], skeleton: Skeleton) -> np.ndarray:
    """Per channel: 1 for an angle in degrees ((180/pi)^2 for radians, so distances are in degrees), 0 otherwise.

    A BVH model's coded rotation channels (``Hips.vx`` ...) are in degrees. If no
    channel is an angle, every channel counts the same.
    """
    scale = (180.0 / np.pi) ** 2 if skeleton.units.angle == "rad" else 1.0
    w = np.array([scale if is_rotation(c) else 1.0 if c.rsplit(".", 1)[-1] in CODED_ROTATION else 0.0 for c in channels])
    return w if w.any() else np.ones(len(channels))


def joint_limits(channels: tuple[str, ...], skeleton: Skeleton) -> tuple[np.ndarray, np.ndarray]:
    """The skeleton's joint limits (ASF ``limits``, its angle unit) per channel, ``(-inf, inf)`` where there are none."""
    low = np.full(len(channels), -np.inf)
    high = np.full(len(channels), np.inf)
    names = set(skeleton.bone_names) if not skeleton.is_bvh else set()
    for j, c in enumerate(channels):
        bone, _, dof = c.rpartition(".")
        if bone not in names:
            continue
        b = skeleton.bone(bone)
        dofs = tuple(d.lower() for d in b.dof)
        if b.limits and dof.lower() in dofs and len(b.limits) == len(dofs):
            low[j], high[j] = b.limits[dofs.index(dof.lower())]
    return low, high


def limit_excess(values: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """How far values (T, C) leave the limits per channel at most, shape (C,), 0 where they stay inside."""
    out = np.maximum(0.0, np.maximum(low - values, values - high))
    return np.nan_to_num(out.max(axis=0), nan=0.0, posinf=0.0)


@dataclass(frozen=True)
class MovementExtras:
    """What a rhythmic movement keeps beside its DMP (see the module docstring)."""

    distribution: WeightDistribution | None
    limit_excess: np.ndarray
    metric: np.ndarray | None
    tempo: Tempo | None = None


def movement_extras(
    lab: LabelData,
    dmp: DiscreteDMP | RhythmicDMP,
    channels: tuple[str, ...],
    skeleton: Skeleton,
    encode: Callable[[np.ndarray], np.ndarray],
    decode: Callable[[np.ndarray], np.ndarray],
) -> MovementExtras:
    """The distribution (rhythmic), the data's excess beyond the joint limits and the decoder's metric (rhythmic)."""
    seqs = lab.sequences if lab.sequences else tuple(lab.demos)
    frames = np.concatenate(seqs)
    low, high = joint_limits(channels, skeleton)
    excess = limit_excess(frames, low, high)
    if not isinstance(dmp, RhythmicDMP) or not dmp.has_demos:
        return MovementExtras(distribution=None, limit_excess=excess, metric=None)
    metric = pullback_factor(decode, encode(frames[::3]), weights=angle_weights(channels, skeleton))
    dist = WeightDistribution.of_dmp(dmp)
    tempo = None
    if lab.sequences and dmp.demo_periods_ is not None and len(seqs) > 1:
        # the demonstrations at their own lengths (a resampled label has lost them: no tempo model)
        tempo = Tempo.fit(dist.coordinates(demo_thetas(dmp)), dmp.demo_periods_, np.array([len(q) for q in seqs]), dmp.dt_)
    return MovementExtras(distribution=dist, limit_excess=excess, metric=metric, tempo=tempo)
