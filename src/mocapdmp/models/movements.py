"""A model's movements: each label's DMP in the model's space, and what it keeps beside it.

A :class:`Movement` is one label's DMP (discrete or phase-aligned
rhythmic), the fill of the channels the model does not model, and, for a
rhythmic movement fitted to several demonstrations, the distribution of
their parameters (sampling, conditioning), how far they leave the joint
limits, and a factor of the decoder's pull-back metric (to compare latent
frames as joint angles). A :class:`MovementSet` is every movement of a
model by label. Neither knows the codec: rolling a movement's DMP out
(:meth:`Movement.rollout`) happens in the model's space; decoding is the
model's (:mod:`mocapdmp.models.model`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.errors import ConfigError, DataError, UnknownNameError
from ..core.motion import Motion
from ..dmp import DiscreteDMP, RhythmicDMP
from ..dmp.distribution import WeightDistribution
from ..dmp.tempo import Tempo
from .data import DEFAULT_LABEL

DMP = DiscreteDMP | RhythmicDMP

State = tuple[np.ndarray, np.ndarray]
"""A DMP state ``(y, yd)`` in the model's space, shape (K,) each."""


@dataclass
class Movement:
    """One movement of a model: its DMP in the model's space and how to fill the other channels.

    Attributes
    ----------
    label : str
    dmp : DiscreteDMP or RhythmicDMP
    fill : ndarray, shape (F,)
        Values of the channels the model does not model.
    names : tuple of str
        The training motions (its demonstrations).
    distribution : WeightDistribution or None
        A rhythmic movement's distribution of its demonstrations' parameters
        (weights, anchor, period); None for a discrete one or an old checkpoint.
    limit_excess : ndarray, shape (C,), or None
        How far its own demonstrations leave the skeleton's joint limits.
    metric : ndarray, shape (K, K), or None
        A factor of the decoder's pull-back metric at its frames (angles in degrees).
    tempo : Tempo or None
        How a rhythmic movement's period goes with its shape and its trials' length (:mod:`mocapdmp.dmp.tempo`).
    cycle : ndarray, shape (360, C), or None
        The limit cycle decoded to the modelled channels: a cache, never stored.
    """

    label: str
    dmp: DMP
    fill: np.ndarray
    names: tuple[str, ...] = ()
    distribution: WeightDistribution | None = None
    limit_excess: np.ndarray | None = None
    metric: np.ndarray | None = None
    tempo: Tempo | None = None
    cycle: np.ndarray | None = field(default=None, repr=False, compare=False)

    @property
    def dt(self) -> float:
        return self.dmp.dt_

    @property
    def fps(self) -> float:
        return 1.0 / self.dmp.dt_

    @property
    def rhythmic(self) -> bool:
        return isinstance(self.dmp, RhythmicDMP)

    @property
    def goal(self) -> np.ndarray:
        """The DMP's goal in the model's space (a rhythmic DMP's anchor), shape (K,)."""
        return self.dmp.anchor_ if isinstance(self.dmp, RhythmicDMP) else self.dmp.goal_

    @property
    def start(self) -> State:
        """The DMP's stored start state (a rhythmic DMP's: on its limit cycle at phase 0)."""
        return self.dmp.y0_, self.dmp.yd0_

    def rhythmic_dmp(self, what: str) -> RhythmicDMP:
        """The movement's rhythmic DMP; a :class:`ConfigError` naming ``what`` needs it if it is discrete."""
        if not isinstance(self.dmp, RhythmicDMP):
            raise ConfigError(f"{what} needs a rhythmic movement; {self.label!r} is a discrete DMP (train with --dmp auto "
                              "or rhythmic on periodic motions)")  # fmt: skip
        return self.dmp

    def rollout(
        self,
        *,
        frames: int | None = None,
        tau: float | None = None,
        cycles: float | None = None,
        start: State | None = None,
        goal: np.ndarray | None = None,
        dt: float | None = None,
        phase: float | None = None,
        weights: np.ndarray | None = None,
    ) -> np.ndarray:
        """The DMP rolled out in the model's space, shape (T, K).

        ``start`` is a ``(z0, zd0)`` state and ``goal`` a goal in that space;
        ``phase`` the start phase of a rhythmic movement (default 0, where
        its stored start is). ``cycles`` and ``weights`` (forcing weights
        other than its own, e.g. the shape of another tempo:
        :func:`mocapdmp.models.inference.at_tempo`) need a rhythmic movement.
        """
        y0, yd0 = (None, None) if start is None else start
        if isinstance(self.dmp, RhythmicDMP):
            return self.dmp.rollout(n_frames=frames, cycles=cycles, tau=tau, y0=y0, yd0=yd0, goal=goal, dt=dt,
                                    phase=0.0 if phase is None else float(phase), weights=weights)  # fmt: skip
        if weights is not None:
            raise ConfigError(f"movement {self.label!r} is a discrete DMP: it has no shape to choose by tempo")
        if cycles is not None:
            raise ConfigError(f"movement {self.label!r} is a discrete DMP: --cycles needs a rhythmic one (--dmp rhythmic)")
        return self.dmp.rollout(n_frames=frames, tau=tau, y0=y0, yd0=yd0, goal=goal, dt=dt)


class MovementSet(dict[str, Movement]):
    """A model's movements by label, in training order."""

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(self)

    def pick(self, label: str | None) -> Movement:
        """The movement ``label``; may be left out (None) when there is only one."""
        if label is None:
            if len(self) == 1:
                return next(iter(self.values()))
            raise ConfigError(f"the model knows {len(self)} movements; choose one of {', '.join(self)}")
        try:
            return self[label]
        except KeyError:
            raise UnknownNameError("movement", label, tuple(self)) from None

    def label_for(self, motion: Motion) -> str:
        """The movement a motion belongs to: its label, or the only movement."""
        if motion.label in self:
            return str(motion.label)
        if len(self) == 1:
            return next(iter(self))
        if motion.label is None or motion.label == DEFAULT_LABEL:
            raise DataError(f"motion {motion.name!r} has no label; the model knows {', '.join(self)}: label it on import")
        raise UnknownNameError("movement", motion.label, tuple(self))
