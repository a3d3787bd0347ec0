"""Training data: motions turned into equal-length demonstrations per movement.

Shared by every model kind, so they all see the same channels, the same
unwrapped angles and the same per-label resampling.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..core.channels import joint_channels, resolve_channels
from ..core.errors import DataError, SkeletonMismatchError, UnknownNameError
from ..core.motion import Motion, resample_values, unwrap_angles
from ..core.skeleton import Skeleton
from .config import TrainConfig
from .rootmotion import DERIVED, ROOT_MODES, root_features

DEFAULT_LABEL = "movement"


@dataclass(frozen=True)
class LabelData:
    """The demonstrations of one movement.

    Attributes
    ----------
    label : str
    demos : ndarray, shape (D, T, C)
        Modelled channels, unwrapped, every demonstration resampled to T frames.
    dt : float
        Seconds per frame of ``demos`` (``1 / fps`` unless ``resample`` changed it).
    names : tuple of str
        The motions the demonstrations came from.
    fill : ndarray, shape (F,)
        Mean of each non-modelled channel over all frames of all demonstrations.
    sequences : tuple of ndarray, shape (T_d, C) each
        The same demonstrations at their own length and the data's frame rate, not
        resampled (a periodic movement keeps its cadence). Empty: use ``demos``.
    """

    label: str
    demos: np.ndarray
    dt: float
    names: tuple[str, ...]
    fill: np.ndarray
    sequences: tuple[np.ndarray, ...] = ()


@dataclass(frozen=True)
class TrainingData:
    skeleton: Skeleton
    channels: tuple[str, ...]
    fill_channels: tuple[str, ...]
    fps: float
    labels: tuple[LabelData, ...]
    notes: tuple[str, ...] = ()

    @property
    def frames(self) -> np.ndarray:
        """Every demonstration frame of every movement, shape (n_frames, C)."""
        return np.concatenate([lab.demos.reshape(-1, lab.demos.shape[-1]) for lab in self.labels])

    def label(self, name: str) -> LabelData:
        for lab in self.labels:
            if lab.label == name:
                return lab
        raise KeyError(name)


def angle_period(skeleton: Skeleton) -> float:
    return 360.0 if skeleton.units.angle == "deg" else 2.0 * np.pi


def model_values(motion: Motion, channels: Sequence[str]) -> np.ndarray:
    """A motion's values of ``channels``, unwrapped along time, shape (n_frames, len(channels)).

    Derived root channels (:data:`mocapdmp.models.rootmotion.DERIVED`) are
    computed from the root's translation and rotation.
    """
    derived = [c for c in channels if c in DERIVED]
    if derived:
        plain = [c for c in channels if c not in DERIVED]
        base = model_values(motion, plain) if plain else np.zeros((motion.n_frames, 0))
        feats = root_features(motion)
        out = np.empty((motion.n_frames, len(channels)))
        for j, c in enumerate(channels):
            out[:, j] = feats[:, DERIVED.index(c)] if c in DERIVED else base[:, plain.index(c)]
        return out
    missing = [c for c in channels if c not in motion.channels]
    if missing:
        raise SkeletonMismatchError(
            f"motion {motion.name!r} lacks {len(missing)} of the {len(channels)} modelled channels "
            f"(e.g. {', '.join(missing[:4])}): is it on the model's skeleton?"
        )
    values = motion.select(channels).values
    rot = np.array([c.split(".", 1)[1].lower() in ("rx", "ry", "rz") for c in channels])
    out = values.copy()
    if rot.any():
        out[:, rot] = unwrap_angles(values[:, rot], period=angle_period(motion.skeleton))
    return out


def prepare(motions: Sequence[Motion], config: TrainConfig) -> TrainingData:
    """Build :class:`TrainingData` from motions and the data part of ``config``.

    Raises
    ------
    DataError
        No motions, too-short motions or missing values.
    SkeletonMismatchError
        Motions on different skeletons or with different channels.
    """
    if not motions:
        raise DataError("no motions to train on")
    first = motions[0]
    notes: list[str] = []
    for m in motions[1:]:
        if not m.skeleton.same_structure(first.skeleton) or m.channels != first.channels:
            raise SkeletonMismatchError(
                f"motion {m.name!r} has other channels than {first.name!r}: all training motions need the same skeleton"
            )
    fps = first.fps
    prepared = []
    for m in motions:
        if m.fps != fps:
            notes.append(f"resampled {m.name} from {m.fps:g} to {fps:g} fps")
            m = m.resample(fps=fps)
        if m.n_frames < 4:
            raise DataError(f"motion {m.name!r} has {m.n_frames} frames; at least 4 are needed")
        if np.isnan(m.values).any():
            raise DataError(f"motion {m.name!r} has missing (NaN) values; fill them first (mocapdmp reconstruct)")
        prepared.append(m)

    if config.channels:
        channels = resolve_channels(config.channels, first.skeleton, among=first.channels)
    else:
        channels = joint_channels([m.values for m in prepared], first.channels, threshold=config.constant_threshold)
    if not channels:
        raise DataError("no channel to model: every channel is constant or the root")
    if config.root not in ROOT_MODES:
        raise UnknownNameError("root mode", config.root, ROOT_MODES)
    if config.root == "learned":
        needed = [c for c in ("root.TX", "root.TY", "root.TZ") if c not in first.channels]
        if needed:
            raise DataError(f"--root learned needs the root's translation channels; the motions lack {', '.join(needed)}")
        channels = tuple(c for c in channels if c != "root.TY") + ("root.TY", *DERIVED)
    fill_channels = tuple(c for c in first.channels if c not in channels)

    by_label: dict[str, list[Motion]] = {}
    for m in prepared:
        by_label.setdefault(m.label or DEFAULT_LABEL, []).append(m)
    labels = []
    for label, group in by_label.items():
        lengths = [m.n_frames for m in group]
        n = config.resample or int(round(float(np.median(lengths))))
        duration = float(np.median([m.duration for m in group]))
        sequences = tuple(model_values(m, channels) for m in group)
        demos = np.stack([resample_values(v, n) for v in sequences])
        if fill_channels:
            fill = np.concatenate([m.select(fill_channels).values for m in group]).mean(axis=0)
        else:
            fill = np.zeros(0)
        if any(length != n for length in lengths):
            notes.append(f"{label}: {len(group)} demonstrations resampled to {n} frames")
        # at the default length the demonstrations keep the source frame rate
        dt = 1.0 / fps if config.resample is None else duration / (n - 1)
        labels.append(
            LabelData(label=label, demos=demos, dt=dt, names=tuple(m.name for m in group), fill=fill, sequences=sequences)
        )
    return TrainingData(
        skeleton=first.skeleton, channels=channels, fill_channels=fill_channels, fps=fps,
        labels=tuple(labels), notes=tuple(notes),
    )  # fmt: skip
