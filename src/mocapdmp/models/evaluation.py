"""How well a model reproduces a motion: its free rollout from the motion's first state, or from its first frames."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import ConfigError, DataError, UnknownNameError
from ..core.motion import Motion
from ..dmp.fit import derivatives
from .data import model_values
from .inference import at_tempo, phase_of, predict
from .model import Model

GOAL_SOURCES = ("stored", "own")


@dataclass(frozen=True)
class Reproduction:
    """A motion and the model's free rollout of it, both in degrees on the modelled channels.

    ``channels`` are the skeleton's (:attr:`Model.source_channels`): a BVH
    model's rollout is decoded into Euler angles, continuous from the
    motion's first frame; ``modelled`` is the rollout in the model's own
    channels (coded where the model codes). ``observed``: how many of the
    first frames the model saw (0: only the first state); those frames of
    ``generated`` are the observed ones.
    """

    name: str
    label: str
    truth: np.ndarray
    generated: np.ndarray
    channels: tuple[str, ...]
    fps: float
    modelled: np.ndarray
    notes: tuple[str, ...] = ()
    observed: int = 0
    latent: np.ndarray | None = None
    """The free rollout's latent trajectory (T, K) (None for a prediction from observed frames)."""


def encode_state(model: Model, values: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Encode a trajectory (T, C): returns ``(z, z0, zd0, z_goal)`` (goal: the last frame)."""
    z = model.encode(values)
    zd0 = derivatives(z, dt)[0][0] if z.shape[0] >= 3 else np.zeros(z.shape[1])
    return z, z[0], zd0, z[-1]


TEMPO_SOURCES = ("movement", "frames", "length")


def reproduce(
    model: Model, motion: Motion, *, goal: str = "stored", observe: int = 0, tempo_from: str = "movement"
) -> Reproduction:
    """The model's rollout of ``motion`` from its first state (or from its first ``observe`` frames).

    No teacher forcing. ``goal="stored"`` (the default) uses only what the
    model knows: the movement's stored goal (a rhythmic movement's anchor),
    and for a rhythmic movement the start phase of the motion's first pose
    (:func:`~.inference.phase_of`) at the movement's period. ``goal="own"``
    takes the goal from the motion itself (its last frame; a rhythmic
    movement's mean over every frame): it sees the whole motion, so it is no
    prediction. With ``observe=K`` the first K frames are given
    (:func:`~.inference.predict`). ``tempo_from="length"`` gives the model the
    trial's length: a rhythmic movement then runs at the period the length
    implies, with the shape of that tempo (:func:`~.inference.at_tempo`; a
    discrete movement is stretched to the length either way); with
    ``observe``, the period is also fitted to the K frames, under a prior
    centred on the length's. ``tempo_from="frames"`` fits the period to the
    K frames alone (``observe`` only; the prior: the demonstrations' spread
    about the movement's period). The motion is
    resampled to the movement's frame rate first if needed.
    """
    model.values_of(motion.frames(0, 1))  # the channels match, before anything else
    label = model.label_for(motion)
    mv = model.movement(label)
    notes = []
    at_rate = motion.at_fps(mv.fps)
    if at_rate is not motion:
        notes.append(f"resampled {motion.name} from {motion.fps:g} to {mv.fps:g} fps")
    truth = model.values_of(at_rate)
    if np.isnan(truth).any():
        raise DataError(f"motion {motion.name!r} has missing values; evaluate needs complete motions")
    T = at_rate.n_frames
    if goal not in GOAL_SOURCES:
        raise UnknownNameError("goal source", goal, GOAL_SOURCES)
    if tempo_from not in TEMPO_SOURCES:
        raise UnknownNameError("tempo source", tempo_from, TEMPO_SOURCES)
    by_length = tempo_from == "length"
    if tempo_from == "frames" and not observe:
        raise ConfigError("--tempo-from frames fits the tempo to the observed frames: give them (--observe K)")
    if observe:
        if goal == "own":
            raise ConfigError("--observe predicts from the first frames: it takes no goal from the motion (--goal own)")
        if not 1 <= observe < T:
            raise ConfigError(f"--observe {observe}: {motion.name!r} has {T} frames; observe between 1 and {T - 1}")
        generated = predict(model, truth[:observe], label, T, length_known=by_length,
                            fit_period=by_length or tempo_from == "frames")  # fmt: skip
        latent = None
    else:
        z, z0, zd0, z_goal = encode_state(model, truth, mv.dt)
        g = None
        if goal == "own":
            g = z.mean(axis=0) if mv.rhythmic else z_goal
            what = "its mean over every frame" if mv.rhythmic else "its last frame"
            notes.append(f"{motion.name}: the goal comes from the motion itself ({what}), not from the model")
        phase = phase_of(model, truth[0], label) if mv.rhythmic else None
        weights = tau = None
        if by_length and mv.rhythmic and mv.tempo is not None:
            period = mv.tempo.period_for_length(T, mv.dt)
            weights, anchor = at_tempo(model, label, period)
            g = anchor if g is None else g
            tau = period / mv.dmp.period_  # type: ignore[union-attr]
            notes.append(f"{motion.name}: the tempo comes from its length ({T} frames: a period of {period:.2f} s)")
        latent = mv.rollout(frames=T, start=(z0, zd0), goal=g, phase=phase, weights=weights, tau=tau)
        generated = model.decode(latent)
    modelled = generated
    if model.coding is not None:  # compared as the skeleton's own Euler angles
        truth = model_values(at_rate, model.source_channels)
        generated = model.map.to_source(generated, start=truth[0])
    return Reproduction(
        name=motion.name, label=label, truth=truth, generated=generated, channels=model.source_channels,
        fps=mv.fps, modelled=modelled, notes=tuple(notes), observed=int(observe), latent=latent,
    )  # fmt: skip
