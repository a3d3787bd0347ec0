"""What every model kind shares: DMPs in a (latent) space between an encoder and a decoder.

A model maps the modelled channels to a space where its DMPs live
(``encode``) and back (``decode``, and ``decode_torch``, the same decoder as
a differentiable torch function for optimising in that space). For the
per-joint model both are the identity; for PCA they are linear; for the
autoencoders they are networks. Everything else is written once, here, on
top of those: generation (roll a movement's DMP out and decode), free
rollouts of a motion (``reproduce``), completing the non-modelled channels
and integrating learned root travel. Goal poses, blends and reconstruction
(:mod:`.generation`, :mod:`.reconstruction`) use only this interface, so a
new model kind is one new file and one line in :mod:`.registry`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..core.checkpoint import Checkpoint, MovementState
from ..core.errors import ConfigError, DataError, UnknownNameError
from ..core.motion import Motion
from ..core.skeleton import Skeleton
from ..dmp import DiscreteDMP, RhythmicDMP, dmp_from_state, dmp_state
from ..dmp.fit import derivatives
from .config import TrainConfig
from .data import DEFAULT_LABEL, TrainingData, model_values
from .physics import Grounding
from .rootmotion import DERIVED, heading, integrate

if TYPE_CHECKING:
    import torch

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

    @property
    def goal(self) -> np.ndarray:
        """The DMP's goal in the model's space (a rhythmic DMP's anchor), shape (K,)."""
        return self.dmp.anchor_ if isinstance(self.dmp, RhythmicDMP) else self.dmp.goal_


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
    """Base class of every model kind (see :mod:`mocapdmp.models.registry`).

    A kind implements :meth:`train`, :meth:`encode`, :meth:`decode`,
    :meth:`decode_torch` and :attr:`normaliser`, and (if it learns arrays
    beyond its DMPs) :meth:`extra_params` / :meth:`_restore`.
    """

    kind: ClassVar[str] = ""
    masked_encoding: ClassVar[bool] = False
    """Whether :meth:`encode_observed` reads missing entries as the encoder was trained to (denoising)."""

    config: TrainConfig
    skeleton: Skeleton
    channels: tuple[str, ...]
    fill_channels: tuple[str, ...]
    fps: float
    movements: dict[str, Movement] = field(default_factory=dict)
    history: dict[str, np.ndarray] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    training_frames: np.ndarray | None = field(default=None, repr=False)
    grounding: Grounding | None = field(default=None, repr=False)
    """The floor, the feet and the travel DMPs (:mod:`.physics`); None for a model trained without them."""

    # --- the space the DMPs live in -----------------------------------------
    @abstractmethod
    def encode(self, values: np.ndarray) -> np.ndarray:
        """Modelled channel values (..., C) to the DMP space (..., K)."""

    @abstractmethod
    def decode(self, z: np.ndarray) -> np.ndarray:
        """DMP-space values (..., K) to channel values (..., C)."""

    @abstractmethod
    def decode_torch(self, z: torch.Tensor) -> torch.Tensor:
        """The decoder as a differentiable torch function, to *normalised* channels.

        ``decode(z) == decode_torch(z) * std + mean`` with ``(mean, std) = normaliser``.
        """

    @property
    @abstractmethod
    def normaliser(self) -> tuple[np.ndarray, np.ndarray]:
        """``(mean, std)`` of the modelled channels, shape (C,) each: the units of :meth:`decode_torch`."""

    def encode_observed(self, values: np.ndarray, observed: np.ndarray) -> np.ndarray:
        """Latent codes (T, K) of frames (T, C) with entries missing (``observed`` False).

        By default the missing entries are first imputed from the training
        frames (probabilistic PCA); a denoising model reads them as it was
        trained to (:attr:`masked_encoding`).
        """
        observed = np.asarray(observed, dtype=bool) & np.isfinite(values)
        if observed.all():
            return self.encode(values)
        from .reconstruction.baselines import fill_pca

        return self.encode(fill_pca(values, observed, self.require_training_frames()))

    def autoencode(self, values: np.ndarray, observed: np.ndarray | None = None) -> np.ndarray:
        """Frame-wise ``decode(encode(values))`` (no DMP), shape (..., C)."""
        z = self.encode(values) if observed is None else self.encode_observed(values, observed)
        return self.decode(z)

    def require_training_frames(self) -> np.ndarray:
        """The training frames (n, C) the checkpoint keeps for the baselines and imputation."""
        if self.training_frames is None:
            raise DataError("the checkpoint holds no training frames (needed by the nearest, pca and mean methods)")
        return np.asarray(self.training_frames)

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
        checkpoint = Checkpoint(
            kind=self.kind, config=self.config.to_json(), skeleton=self.skeleton, channels=self.channels,
            fill_channels=self.fill_channels, fps=self.fps, params=params,
            movements=tuple(movements), normaliser=self.extra_normaliser(), history=dict(self.history),
        )  # fmt: skip
        return checkpoint if self.grounding is None else self.grounding.into(checkpoint)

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
        model = cls._restore(checkpoint, base)
        model.grounding = Grounding.from_checkpoint(checkpoint)
        return model

    # --- movements ----------------------------------------------------------------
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

    def label_for(self, motion: Motion) -> str:
        """The movement a motion belongs to: its label, or the only movement."""
        if motion.label in self.movements:
            return motion.label
        if len(self.movements) == 1:
            return next(iter(self.movements))
        if motion.label is None or motion.label == DEFAULT_LABEL:
            raise DataError(
                f"motion {motion.name!r} has no label; the model knows {', '.join(self.labels)}: label it on import"
            )
        raise UnknownNameError("movement", motion.label, self.labels)

    # --- generation ------------------------------------------------------------------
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
        """The movement's DMP rolled out in the model's space, shape (T, K).

        ``start`` is a ``(z0, zd0)`` state and ``goal`` a goal in that space
        (:meth:`encode_state`, :func:`mocapdmp.models.generation.solve_goal`).
        """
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

    def generate(
        self,
        label: str | None = None,
        *,
        name: str | None = None,
        contacts: bool = True,
        travel_start: tuple[np.ndarray, np.ndarray] | None = None,
        **kwargs: Any,
    ) -> Motion:
        """A complete generated motion (every skeleton channel) of movement ``label``; see :meth:`rollout_latent`.

        Where the model learned the root's travel it travels, and with
        ``contacts`` its feet are kept on the floor (:func:`mocapdmp.models.physics.finish`);
        ``travel_start`` is a start state of the travel DMP (:func:`mocapdmp.models.physics.travel_start`).
        """
        from .physics import finish_generated

        return finish_generated(self, label, name=name, contacts=contacts, travel_start=travel_start, **kwargs).motion

    def complete(
        self, values: np.ndarray, label: str | None, *, name: str, fps: float, fill: np.ndarray | None = None
    ) -> Motion:
        """A motion of every skeleton channel: the modelled ones from ``values``, the others from the fill.

        ``fill`` (F,) or (T, F) replaces the movement's stored fill (e.g. a blend
        of two). Learned root speeds are integrated into travel and heading.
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

    def encode_state(self, values: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Encode a trajectory (T, C): returns ``(z, z0, zd0, z_goal)`` (goal: the last frame)."""
        z = self.encode(values)
        if z.shape[0] >= 3:
            zd, _ = derivatives(z, dt)
            zd0 = zd[0]
        else:
            zd0 = np.zeros(z.shape[1])
        return z, z[0], zd0, z[-1]

    def reproduce(self, motion: Motion, *, goal: str = "own") -> Reproduction:
        """Free rollout of ``motion``: from its first state, with its own goal (or the stored one).

        No teacher forcing: the model gets only the start state and the goal.
        The motion is resampled to the movement's frame rate first if needed.
        """
        model_values(motion.frames(0, 1), self.channels)  # the channels match, before anything else
        label = self.label_for(motion)
        mv = self.movement(label)
        notes = []
        at_rate = motion.at_fps(mv.fps)
        if at_rate is not motion:
            notes.append(f"resampled {motion.name} from {motion.fps:g} to {mv.fps:g} fps")
        truth = model_values(at_rate, self.channels)
        if np.isnan(truth).any():
            raise DataError(f"motion {motion.name!r} has missing values; evaluate needs complete motions")
        z, z0, zd0, z_goal = self.encode_state(truth, mv.dt)
        if goal == "own":
            g = z.mean(axis=0) if mv.rhythmic else z_goal
        elif goal == "stored":
            g = None
        else:
            raise UnknownNameError("goal source", goal, ("own", "stored"))
        generated = self.generate_values(label, frames=at_rate.n_frames, start=(z0, zd0), goal=g)
        return Reproduction(
            name=motion.name, label=label, truth=truth, generated=generated, channels=self.channels,
            fps=mv.fps, notes=tuple(notes),
        )  # fmt: skip
