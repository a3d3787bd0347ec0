"""What a model infers about periodic movement: limit cycles, phases, predictions from the first frames, samples.

Functions over a model's codec and movements (:class:`~.model.Model`):

- :func:`limit_cycle`: a rhythmic movement's limit cycle, decoded;
- :func:`phase_of`: the phase of a pose on it;
- :func:`latent_metric`: the decoder's pull-back metric of a movement;
- :func:`predict`: continue a movement from its first K frames (its
  phase, and its tempo where the movement knows how tempo goes with shape);
- :func:`at_tempo`: the shape of a movement at another period;
- :func:`sample`: new variants of a movement within the joint limits.

What each mode may use (issue 28): a free rollout uses the first pose
(its phase) and, where the caller gives it (``reproduce(..., tempo_from=
"length")``), the trial's length, whose tempo :meth:`~mocapdmp.dmp.tempo.Tempo.period_for_length`
estimates; a prediction from K frames also fits the period to them, under a
prior centred on the movement's period (or on the length's, where given).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..core.errors import ConfigError, DataError
from ..dmp import RhythmicDMP
from ..dmp.distribution import (
    WeightDistribution, fit_phase, observed_start, posterior, pullback_factor, sample_within, split_theta, theta_of,
)  # fmt: skip
from ..dmp.rhythmic import phase_of_state
from .model import Model
from .periodic import angle_weights, joint_limits


@dataclass(frozen=True)
class Samples:
    """New variants of a movement: each one's values (T_i, C) and period (s), and what rejection cost."""

    values: tuple[np.ndarray, ...]
    periods: np.ndarray
    rejected: int
    shrunk: int


def limit_cycle(model: Model, label: str | None = None) -> np.ndarray:
    """A rhythmic movement's limit cycle decoded to the modelled channels, (360, C) at phases ``2 pi j / 360``."""
    mv = model.movement(label)
    dmp = mv.rhythmic_dmp("a limit cycle")
    if mv.cycle is None:
        pos, _ = dmp.limit_cycle(360)
        mv.cycle = model.decode(pos)
    return mv.cycle


def phase_of(model: Model, values: np.ndarray, label: str | None = None) -> float:
    """The phase (radians) of a pose (C,) on a rhythmic movement's limit cycle.

    The pose is compared with the decoded cycle on the angle channels, in
    degrees (comparing in the latent space does much worse: see
    docs/benchmarks.md, generalisation).
    """
    cycle = limit_cycle(model, label)
    weights = angle_weights(model.channels, model.skeleton)
    return phase_of_state(cycle, np.asarray(values, dtype=np.float64), weights=weights)


def trial_phases(model: Model, values: np.ndarray, label: str | None = None) -> np.ndarray:
    """The phase of every frame of a trial (T, C) of a rhythmic movement, at one cadence (radians, unwrapped).

    Each frame's nearest point of the decoded limit cycle (angle channels in
    degrees, :func:`phase_of`'s distance, on the cycle's 360 samples), the
    sequence unwrapped, then a straight line fitted to it (least squares): a
    trial's cadence is taken as constant, which a single ambiguous frame
    cannot bend.
    """
    cycle = limit_cycle(model, label)
    w = angle_weights(model.channels, model.skeleton)
    x = np.asarray(values, dtype=np.float64)
    d = np.einsum("tmc,c->tm", (x[:, None, :] - cycle[None]) ** 2, w)
    raw = np.unwrap(2.0 * np.pi * np.argmin(d, axis=1) / cycle.shape[0])
    t = np.arange(x.shape[0], dtype=np.float64)
    if x.shape[0] < 2:
        return raw
    slope, intercept = np.polyfit(t, raw, 1)
    return intercept + slope * t


def latent_metric(model: Model, label: str | None = None) -> np.ndarray:
    """A factor ``L`` (K, K) of the decoder's pull-back metric of a movement (angles in degrees).

    Stored at training; for older checkpoints computed from the training frames
    (the identity when there are none).
    """
    mv = model.movement(label)
    if mv.metric is None:
        K = mv.dmp.weights_.shape[1]
        if model.training_frames is None:
            return np.eye(K)
        z = model.encode(np.asarray(model.training_frames)[::3])
        mv.metric = pullback_factor(model.decode, z, weights=angle_weights(model.channels, model.skeleton))
    return mv.metric


def at_tempo(model: Model, label: str | None, period: float) -> tuple[np.ndarray, np.ndarray]:
    """A rhythmic movement's forcing weights (N, K) and anchor (K,) at ``period`` (s): the shape that tempo implies.

    The posterior mean of its demonstrations' parameters given the period
    (:class:`~mocapdmp.dmp.tempo.Tempo`); its own weights and anchor where
    it knows no tempo model (a checkpoint from before it, one demonstration).
    """
    mv = model.movement(label)
    dmp = mv.rhythmic_dmp("a tempo")
    if mv.distribution is None or mv.tempo is None:
        return dmp.weights_, dmp.anchor_
    theta = mv.distribution.mean + mv.distribution.factor @ mv.tempo.coordinates(period)
    return split_theta(theta, dmp.anchor_.size)


def predict(
    model: Model, observed: np.ndarray, label: str | None, n_frames: int, *, anchor: bool = True,
    fit_period: bool | None = None, length_known: bool = False,
) -> np.ndarray:  # fmt: skip
    """Continue a movement from its first K frames: values (n_frames, C), the first K as observed.

    A rhythmic movement: the start phase that best explains the observed
    frames (least squares in the decoder's pull-back metric, at the
    movement's period and shared weights; ``fit_period`` also fits the
    period, under a prior centred on its period or, with ``length_known``,
    on the period ``n_frames`` implies; by default only then: where every
    trial of a movement has one cadence, as the shared CMU walks nearly do,
    a period fitted to a few frames alone made the leave-one-out predictions
    worse, docs/benchmarks.md, generalisation), then the shape of that tempo (:func:`at_tempo`)
    and (``anchor``) the anchor's posterior mean given the frames under the
    prior of the demonstrations' anchors; rolled out from the first observed
    state. A discrete movement has no phase to fix: its rollout from
    the first observed state towards its stored goal.

    Parameters
    ----------
    observed : array, shape (K, C)
        The first K frames, the modelled channels at the movement's frame rate.
    """
    observed = np.asarray(observed, dtype=np.float64)
    K = observed.shape[0]
    if K < 1 or n_frames < K or observed.ndim != 2 or observed.shape[1] != len(model.channels):
        raise ConfigError(f"predict needs 1 to {n_frames} observed frames of {len(model.channels)} channels, got {observed.shape}")
    if not np.isfinite(observed).all():
        raise DataError("the observed frames have missing values")
    mv = model.movement(label)
    z = model.encode(observed)
    y0, yd0 = observed_start(z, mv.dt)
    if not isinstance(mv.dmp, RhythmicDMP):
        out = model.decode(mv.rollout(frames=n_frames, start=(y0, yd0)))
    else:
        dmp = mv.dmp
        metric = latent_metric(model, mv.label)
        tempo = mv.tempo
        fit_period = (tempo is not None and length_known) if fit_period is None else fit_period
        mean_period = tempo.period_for_length(n_frames, mv.dt) if length_known and tempo is not None else None
        period_std = mean_period * tempo.log_cycles_std if mean_period is not None and tempo is not None else None
        fit = fit_phase(dmp, z, metric=metric, fit_period=fit_period, period_mean=mean_period,
                        period_std=period_std if period_std else None)  # fmt: skip
        W, g = at_tempo(model, mv.label, fit.period) if tempo is not None else (dmp.weights_, dmp.anchor_)
        if anchor and dmp.has_demos:
            prior = WeightDistribution.of_dmp(dmp, part="anchor")
            prior = dataclasses.replace(prior, mean=theta_of(W, g))
            W, g = split_theta(posterior(dmp, prior, z, phase=fit.phase, period=fit.period, metric=metric), g.size)
        zs = dmp.rollout(n_frames=n_frames, y0=y0, yd0=yd0, goal=g, weights=W, phase=fit.phase, tau=fit.period / dmp.period_)
        out = model.decode(zs)
    out[:K] = observed
    return out


def sample(
    model: Model,
    label: str | None,
    n: int,
    rng: np.random.Generator,
    *,
    frames: int | None = None,
    cycles: float | None = None,
    limits: bool = True,
) -> Samples:
    """``n`` new variants of a rhythmic movement, drawn from its distribution within the joint limits.

    Each draw (weights, anchor and period from :attr:`~.movements.Movement.distribution`)
    is rolled out on its own limit cycle from phase 0 and decoded; it is
    kept only if every output frame lies within the skeleton's joint limits
    widened by how far the movement's own demonstrations leave them
    (:func:`mocapdmp.dmp.distribution.sample_within`). Length: ``frames``,
    ``cycles`` of each draw's period, or the demonstrations' (median) length.
    ``limits=False`` keeps every draw (plain Gaussian samples, for comparison).
    """
    mv = model.movement(label)
    dmp = mv.rhythmic_dmp("sampling")
    if mv.distribution is None:
        raise ConfigError(f"movement {mv.label!r} holds no distribution to sample from (the checkpoint was written "
                          "before they were kept): train it again")  # fmt: skip
    if frames is not None and cycles is not None:
        raise ConfigError("give a number of frames or of cycles, not both")
    low, high = joint_limits(model.channels, model.skeleton)
    excess = np.zeros(len(model.channels)) if mv.limit_excess is None else mv.limit_excess
    low, high = (low - excess, high + excess) if limits else (np.full_like(low, -np.inf), np.full_like(high, np.inf))
    K = dmp.anchor_.size

    def render(theta: np.ndarray, period: float) -> np.ndarray:
        W, g = split_theta(theta, K)
        speed = period / dmp.period_
        pos, vel = dmp.limit_cycle(360, weights=W, anchor=g, tau=speed)
        n_out = frames if cycles is None else None
        z = dmp.rollout(n_frames=n_out, cycles=cycles, tau=speed, y0=pos[0], yd0=vel[0], goal=g, weights=W)
        return model.decode(z)

    dist, tempo = mv.distribution, mv.tempo
    draw = None
    if tempo is not None:

        def draw(r: np.random.Generator) -> tuple[np.ndarray, float, np.ndarray]:
            # shape and tempo together: a slower walk is not a slowed-down walk (mocapdmp.dmp.tempo)
            a = r.standard_normal(dist.rank)
            period = float(np.clip(tempo.draw_period(a, r), 0.8 * dist.period_mean, 1.2 * dist.period_mean))
            return dist.mean + dist.factor @ a, period, a

    draws = sample_within(dist, n, rng, render, low, high, draw=draw)
    values = tuple(render(th, p) for th, p in zip(draws.thetas, draws.periods))
    return Samples(values=values, periods=draws.periods, rejected=draws.rejected, shrunk=draws.shrunk)
