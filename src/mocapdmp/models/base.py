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
from ..core.rotations import RotationCoding, euler_joints
from ..core.skeleton import Skeleton, is_rotation
from ..dmp import DiscreteDMP, RhythmicDMP, dmp_from_state, dmp_state
from ..dmp.fit import derivatives
from .config import TrainConfig
from .data import DEFAULT_LABEL, TrainingData, coded_values, model_values, source_values
from .physics import Grounding
from .rootmotion import DERIVED, heading, integrate, travel_axes, turn_root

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
    """A motion and the model's free rollout of it, both in degrees on the modelled channels.

    ``channels`` are the skeleton's (:attr:`Model.source_channels`): a BVH
    model's rollout is decoded into Euler angles, continuous from the
    motion's first frame.
    """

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
    coding: RotationCoding | None = field(default=None, repr=False)
    """How joint rotations are coded (BVH models, see :mod:`mocapdmp.models.data`); ``channels`` are then coded."""

    grounding: Grounding | None = field(default=None, repr=False)
    """The floor, the feet and the travel DMPs (:mod:`.physics`); None for a model trained without them."""

    # --- the channels -------------------------------------------------------
    @property
    def source_channels(self) -> tuple[str, ...]:
        """The skeleton channels the model reads and writes (Euler angles), and the derived root channels.

        Equal to :attr:`channels` unless rotations are coded.
        """
        if self.coding is None:
            return self.channels
        return self.coding.channels + tuple(c for c in self.channels if c in DERIVED)

    @property
    def selection(self) -> tuple[str, ...]:
        """Channel names that select the model's channels again (``TrainConfig.channels``, to resume training)."""
        return self.channels if self.coding is None else self.coding.channels

    def values_of(self, motion: Motion) -> np.ndarray:
        """A motion in the model's channels (coded where the model codes), shape (T, C)."""
        return model_values(motion, self.channels, self.coding)

    def to_source(self, values: np.ndarray, *, start: np.ndarray | None = None) -> np.ndarray:
        """Model channel values (T, C) as :attr:`source_channels` values (T, S), Euler angles continuous.

        ``start`` (values of :attr:`source_channels` for one frame) picks the
        Euler branch and turn of frame 0.
        """
        if self.coding is None:
            return values
        coded = [self.channels.index(c) for c in self.coding.coded]
        first = None if start is None else np.asarray(start)[: len(self.coding.channels)]
        euler = source_values(np.asarray(values)[:, coded], self.coding, start=first)
        derived = [self.channels.index(c) for c in self.channels if c in DERIVED]
        return np.concatenate([euler, np.asarray(values)[:, derived]], axis=1)

    def model_pose(self, pose: dict[str, float], reference: np.ndarray) -> dict[str, float]:
        """A pose on :attr:`source_channels` (channel -> value) as values of model channels.

        Without a coding it is the pose itself. With one, a joint any of whose
        Euler channels the pose names is coded whole: its other angles come
        from ``reference`` (a point (K,) of the DMP space, e.g. the stored
        goal) decoded.
        """
        if self.coding is None:
            return dict(pose)
        coding = self.coding
        base = dict(zip(self.source_channels, self.to_source(self.decode(np.asarray(reference)[None]))[0]))
        base.update(pose)
        out: dict[str, float] = {}
        joints = euler_joints(self.skeleton, coding.channels)
        for joint, (_order, names) in joints.items():
            if joint in coding.joints and set(names) & set(pose):
                one = Motion(
                    values=np.array([[base[c] for c in coding.channels]]), channels=coding.channels,
                    fps=self.fps, skeleton=self.skeleton, name="pose",
                )  # fmt: skip
                coded = dict(zip(coding.coded, coded_values(one, coding)[0]))
                for axis in ("vx", "vy", "vz"):
                    out[f"{joint}.{axis}"] = float(coded[f"{joint}.{axis}"])
        for c, v in pose.items():
            if c in self.channels:
                out[c] = float(v)
        return out

    def pose_error(self, z: np.ndarray, pose: dict[str, float]) -> float:
        """RMS difference between ``decode(z)`` (z of shape (K,)) and ``pose`` on its channels (angles in degrees, modulo a turn)."""
        if self.coding is None:
            idx = [self.channels.index(c) for c in pose]
            target = np.array([pose[c] for c in pose], dtype=np.float64)
            return float(np.sqrt(np.mean((self.decode(z[None])[0][idx] - target) ** 2)))
        values = self.to_source(self.decode(np.asarray(z)[None]))[0]
        idx = [self.source_channels.index(c) for c in pose]
        diff = values[idx] - np.array([pose[c] for c in pose], dtype=np.float64)
        turn = 360.0 if self.skeleton.units.angle == "deg" else 2 * np.pi
        angle = np.array([is_rotation(c) for c in pose])
        diff[angle] = (diff[angle] + turn / 2) % turn - turn / 2
        return float(np.sqrt(np.mean(diff**2)))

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
            coding=self.coding,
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
            training_frames=checkpoint.params.get("training_frames"), coding=checkpoint.coding,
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
        of two). Coded rotations are decoded into the joints' Euler angles
        (continuous, principal at frame 0). Learned root speeds are
        integrated into travel and heading.
        """
        mv = self.movement(label)
        full = np.empty((values.shape[0], len(self.skeleton.channels)))
        index = self.skeleton.channel_index
        source, out = self.channels, values
        if self.coding is not None:
            source, out = self.source_channels, self.to_source(values)
        plain = [j for j, c in enumerate(source) if c in index]
        full[:, [index[source[j]] for j in plain]] = out[:, plain]
        if self.fill_channels:
            full[:, [index[c] for c in self.fill_channels]] = mv.fill if fill is None else fill
        if DERIVED[0] in self.channels:
            full = self._integrate_root(full, values, fps, name)
        return Motion(values=full, channels=self.skeleton.channels, fps=fps, skeleton=self.skeleton, name=name, label=mv.label)

    def _integrate_root(self, full: np.ndarray, values: np.ndarray, fps: float, name: str) -> np.ndarray:
        """Turn the learned body-frame speeds and yaw rate into the body root's travel and heading.

        The body root's horizontal translation channels (``root.TX``/``root.TZ``
        on CMU, ``Hips.tx``/``Hips.tz`` on Bandai-Namco: the skeleton's up
        axis decides, see :mod:`.rootmotion`) start at the first frame's and
        follow the integrated speeds; the body root turns about the up axis
        by the integrated yaw (:func:`.rootmotion.turn_root`).
        """
        index = self.skeleton.channel_index
        feats = np.stack([values[:, self.channels.index(c)] for c in DERIVED], axis=1)
        still = Motion(values=full[:1], channels=self.skeleton.channels, fps=fps, skeleton=self.skeleton, name=name)
        psi0 = float(heading(still)[0])
        across, _, along = travel_axes(self.skeleton)
        x, z, psi = integrate(feats, fps, x0=full[0, index[across]], z0=full[0, index[along]], psi0=psi0)
        full[:, index[across]] = x
        full[:, index[along]] = z
        turn_root(self.skeleton, full, psi - psi0)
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
        self.values_of(motion.frames(0, 1))  # the channels match, before anything else
        label = self.label_for(motion)
        mv = self.movement(label)
        notes = []
        at_rate = motion.at_fps(mv.fps)
        if at_rate is not motion:
            notes.append(f"resampled {motion.name} from {motion.fps:g} to {mv.fps:g} fps")
        truth = self.values_of(at_rate)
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
        if self.coding is not None:  # compared as the skeleton's own Euler angles
            truth = model_values(at_rate, self.source_channels)
            generated = self.to_source(generated, start=truth[0])
        return Reproduction(
            name=motion.name, label=label, truth=truth, generated=generated, channels=self.source_channels,
            fps=mv.fps, notes=tuple(notes),
        )  # fmt: skip
