"""What every model kind shares: DMPs in a (latent) space between an encoder and a decoder.

A model maps the modelled channels to a space where its DMPs live
(``encode``) and back (``decode``). For the per-joint model both are the
identity; for PCA they are linear; for the autoencoders they are networks.
Generation and evaluation are the same for all of them: encode the start
(and goal), roll the movement's DMP out, decode.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from ..core.checkpoint import Checkpoint, MovementState
from ..core.errors import ConfigError, DataError, UnknownNameError
from ..core.motion import Motion
from ..core.skeleton import Skeleton
from ..dmp import DiscreteDMP, RhythmicDMP, dmp_from_state, dmp_state
from ..dmp.fit import derivatives
from .config import TrainConfig
from .data import DEFAULT_LABEL, TrainingData, model_values
from .rootmotion import DERIVED, heading, integrate

DMP = DiscreteDMP | RhythmicDMP


@dataclass
class Movement:
    """One movement of a model: its DMP in the model's space and how to fill the other channels."""

    label: str
    dmp: DMP
    fill: np.ndarray
    names: tuple[str, ...] = ()

    @property
    def dt(self) -> float:
        return self.dmp.dt_

    @property
    def fps(self) -> float:
        return 1.0 / self.dmp.dt_

    @property
    def rhythmic(self) -> bool:
        return isinstance(self.dmp, RhythmicDMP)


@dataclass(frozen=True)
class Reproduction:
    """A motion and the model's free rollout of it, both in degrees on the modelled channels."""

    name: str
    label: str
    truth: np.ndarray
    generated: np.ndarray
    channels: tuple[str, ...]
    fps: float
    notes: tuple[str, ...] = ()


@dataclass
class Model(ABC):
    """Base class of every model kind (see :mod:`mocapdmp.models.registry`)."""

    kind: ClassVar[str] = ""

    config: TrainConfig
    skeleton: Skeleton
    channels: tuple[str, ...]
    fill_channels: tuple[str, ...]
    fps: float
    movements: dict[str, Movement] = field(default_factory=dict)
    history: dict[str, np.ndarray] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    training_frames: np.ndarray | None = field(default=None, repr=False)

    # --- the space the DMPs live in -----------------------------------------
    @abstractmethod
    def encode(self, values: np.ndarray) -> np.ndarray:
        """Modelled channel values (T, C) to the DMP space (T, K)."""

    @abstractmethod
    def decode(self, z: np.ndarray) -> np.ndarray:
        """DMP-space trajectory (T, K) to channel values (T, C)."""

    # --- training -------------------------------------------------------------
    @classmethod
    @abstractmethod
    def train(
        cls, data: TrainingData, config: TrainConfig, progress: Any = None, resume: Model | None = None
    ) -> Model:
        """Fit a model to prepared training data (``resume``: continue training that model)."""

    # --- checkpoints ------------------------------------------------------------
    def extra_params(self) -> dict[str, np.ndarray]:
        """Learned arrays beyond the DMPs (network weights, PCA basis)."""
        return {}

    def extra_normaliser(self) -> dict[str, np.ndarray]:
        return {}

    @classmethod
    def _restore(cls, checkpoint: Checkpoint, base: dict[str, Any]) -> Model:
        return cls(**base)

    def to_checkpoint(self) -> Checkpoint:
        movements = []
        for m in self.movements.values():
            arrays, attrs = dmp_state(m.dmp)
            arrays = {**arrays, "fill": m.fill, "names": np.array(m.names, dtype=object)}
            movements.append(MovementState(label=m.label, arrays=arrays, attrs=attrs))
        params = self.extra_params()
        if self.training_frames is not None:
            params["training_frames"] = np.asarray(self.training_frames)
        return Checkpoint(
            kind=self.kind, config=self.config.to_json(), skeleton=self.skeleton, channels=self.channels,
            fill_channels=self.fill_channels, fps=self.fps, params=params,
            movements=tuple(movements), normaliser=self.extra_normaliser(), history=dict(self.history),
        )  # fmt: skip

    @classmethod
    def from_checkpoint(cls, checkpoint: Checkpoint) -> Model:
        movements = {}
        for state in checkpoint.movements:
            arrays = dict(state.arrays)
            fill = np.asarray(arrays.pop("fill"))
            names = tuple(n.decode() if isinstance(n, bytes) else str(n) for n in arrays.pop("names", np.array([])))
            movements[state.label] = Movement(state.label, dmp_from_state(arrays, state.attrs), fill, names)
        base = dict(
            config=TrainConfig.from_json(checkpoint.config), skeleton=checkpoint.skeleton,
            channels=tuple(checkpoint.channels), fill_channels=tuple(checkpoint.fill_channels),
            fps=float(checkpoint.fps), movements=movements, history=dict(checkpoint.history),
            training_frames=checkpoint.params.get("training_frames"),
        )  # fmt: skip
        return cls._restore(checkpoint, base)

    # --- using a model -----------------------------------------------------------
    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(self.movements)

    def movement(self, label: str | None) -> Movement:
        """The movement ``label``; may be left out when the model knows one."""
        if label is None:
            if len(self.movements) == 1:
                return next(iter(self.movements.values()))
            raise ConfigError(f"the model knows {len(self.movements)} movements; choose one of {', '.join(self.labels)}")
        try:
            return self.movements[label]
        except KeyError:
            raise UnknownNameError("movement", label, self.labels) from None

    def rollout_latent(
        self,
        label: str | None = None,
        *,
        frames: int | None = None,
        tau: float | None = None,
        cycles: float | None = None,
        start: tuple[np.ndarray, np.ndarray] | None = None,
        goal: np.ndarray | None = None,
        dt: float | None = None,
    ) -> np.ndarray:
        """The movement's DMP rolled out in the model's space, shape (T, K)."""
        mv = self.movement(label)
        y0, yd0 = (None, None) if start is None else start
        if mv.rhythmic:
            assert isinstance(mv.dmp, RhythmicDMP)
            return mv.dmp.rollout(n_frames=frames, cycles=cycles, tau=tau, y0=y0, yd0=yd0, goal=goal, dt=dt)
        if cycles is not None:
            raise ConfigError(f"movement {mv.label!r} is a discrete DMP: --cycles needs a model trained with --rhythmic")
        return mv.dmp.rollout(n_frames=frames, tau=tau, y0=y0, yd0=yd0, goal=goal, dt=dt)

    def generate_values(self, label: str | None = None, **kwargs: Any) -> np.ndarray:
        """Generated values of the modelled channels, shape (T, C); see :meth:`rollout_latent`."""
        return self.decode(self.rollout_latent(label, **kwargs))

    def complete(
        self, values: np.ndarray, label: str | None, *, name: str, fps: float, fill: np.ndarray | None = None
    ) -> Motion:
        """A motion of every skeleton channel: the modelled ones from ``values``, the others from the fill.

        ``fill`` (F,) or (T, F) replaces the movement's stored fill (e.g. a blend of two).
        """
        mv = self.movement(label)
        full = np.empty((values.shape[0], len(self.skeleton.channels)))
        index = self.skeleton.channel_index
        plain = [j for j, c in enumerate(self.channels) if c in index]
        full[:, [index[self.channels[j]] for j in plain]] = values[:, plain]
        if self.fill_channels:
            full[:, [index[c] for c in self.fill_channels]] = mv.fill if fill is None else fill
        if DERIVED[0] in self.channels:
            full = self._integrate_root(full, values, fps, name)
        return Motion(values=full, channels=self.skeleton.channels, fps=fps, skeleton=self.skeleton, name=name, label=mv.label)

    def _integrate_root(self, full: np.ndarray, values: np.ndarray, fps: float, name: str) -> np.ndarray:
        """Turn the learned body-frame speeds and yaw rate into root travel and heading."""
        index = self.skeleton.channel_index
        feats = np.stack([values[:, self.channels.index(c)] for c in DERIVED], axis=1)
        still = Motion(values=full[:1], channels=self.skeleton.channels, fps=fps, skeleton=self.skeleton, name=name)
        psi0 = float(heading(still)[0])
        x, z, psi = integrate(feats, fps, x0=full[0, index["root.TX"]], z0=full[0, index["root.TZ"]], psi0=psi0)
        full[:, index["root.TX"]] = x
        full[:, index["root.TZ"]] = z
        if "root.RY" in index:
            turn = psi - psi0
            full[:, index["root.RY"]] += np.degrees(turn) if self.skeleton.units.angle == "deg" else turn
        return full

    def generate(
        self,
        label: str | None = None,
        *,
        frames: int | None = None,
        tau: float | None = None,
        cycles: float | None = None,
        start: tuple[np.ndarray, np.ndarray] | None = None,
        goal: np.ndarray | None = None,
        name: str | None = None,
    ) -> Motion:
        """A complete generated motion (every skeleton channel) of movement ``label``.

        ``start`` is a ``(z0, zd0)`` state and ``goal`` a goal in the model's
        space (see :meth:`encode_state`).
        """
        mv = self.movement(label)
        values = self.generate_values(mv.label, frames=frames, tau=tau, cycles=cycles, start=start, goal=goal)
        return self.complete(values, mv.label, name=name or f"{mv.label}-generated", fps=mv.fps)

    def encode_state(self, values: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Encode a trajectory (T, C): returns ``(z, z0, zd0, z_goal)`` (goal: the last frame)."""
        z = self.encode(values)
        if z.shape[0] >= 3:
            zd, _ = derivatives(z, dt)
            zd0 = zd[0]
        else:
            zd0 = np.zeros(z.shape[1])
        return z, z[0], zd0, z[-1]

    def label_for(self, motion: Motion) -> str:
        if motion.label in self.movements:
            return motion.label
        if len(self.movements) == 1:
            return next(iter(self.movements))
        if motion.label is None or motion.label == DEFAULT_LABEL:
            raise DataError(
                f"motion {motion.name!r} has no label; the model knows {', '.join(self.labels)}: label it on import"
            )
        raise UnknownNameError("movement", motion.label, self.labels)

    def reproduce(self, motion: Motion, *, goal: str = "own") -> Reproduction:
        """Free rollout of ``motion``: from its first state, with its own goal (or the stored one).

        No teacher forcing: the model gets only the start state and the goal.
        The motion is resampled to the movement's frame rate first if needed.
        """
        model_values(motion.frames(0, 1), self.channels)  # the channels match, before anything else
        label = self.label_for(motion)
        mv = self.movement(label)
        notes = []
        if abs(motion.fps - mv.fps) > 1e-9 * mv.fps:
            notes.append(f"resampled {motion.name} from {motion.fps:g} to {mv.fps:g} fps")
            motion = motion.resample(fps=mv.fps)
        truth = model_values(motion, self.channels)
        if np.isnan(truth).any():
            raise DataError(f"motion {motion.name!r} has missing values; evaluate needs complete motions")
        z, z0, zd0, z_goal = self.encode_state(truth, mv.dt)
        if goal == "own":
            g = z.mean(axis=0) if mv.rhythmic else z_goal
        elif goal == "stored":
            g = None
        else:
            raise UnknownNameError("goal source", goal, ("own", "stored"))
        generated = self.generate_values(label, frames=motion.n_frames, start=(z0, zd0), goal=g)
        return Reproduction(
            name=motion.name, label=label, truth=truth, generated=generated, channels=self.channels,
            fps=mv.fps, notes=tuple(notes),
        )  # fmt: skip
