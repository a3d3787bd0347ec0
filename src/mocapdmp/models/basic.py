"""The per-joint "Basic DMP" model: one DMP per modelled channel (50 on CMU subject 35)."""

from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

from ..core.channels import STD_FLOOR
from .base import Model, Movement
from .config import TrainConfig
from .data import LabelData, TrainingData
from .periodic import Rhythm, fit_dmp, label_rhythms, make_dmp, movement_extras

__all__ = ["BasicDMPModel", "fit_movement", "fit_movements", "make_dmp"]


def fit_movement(model: Model, lab: LabelData, rhythm: Rhythm | None) -> Movement:
    """A movement's DMP fitted in the model's space, with what a rhythmic movement keeps beside it.

    ``rhythm`` (:func:`mocapdmp.models.periodic.label_rhythms`): the demonstrations'
    periods and phases for a rhythmic DMP, None for a discrete one.
    """
    dmp = fit_dmp(model.config, lab, model.encode, rhythm)
    extras = movement_extras(lab, dmp, model.channels, model.skeleton, model.encode, model.decode)
    return Movement(
        label=lab.label, dmp=dmp, fill=lab.fill, names=lab.names, distribution=extras.distribution,
        limit_excess=extras.limit_excess, metric=extras.metric,
    )  # fmt: skip


def fit_movements(model: Model, data: TrainingData) -> None:
    """Fit every movement of ``data`` into ``model`` (``--dmp auto`` decides each one's DMP type)."""
    rhythms = label_rhythms(data, model.config)
    for lab in data.labels:
        model.movements[lab.label] = fit_movement(model, lab, rhythms[lab.label])


@dataclass
class BasicDMPModel(Model):
    """One DMP per joint channel, sharing the canonical system; no encoder."""

    kind: ClassVar[str] = "dmp"

    def encode(self, values: np.ndarray) -> np.ndarray:
        return np.asarray(values, dtype=np.float64)

    def decode(self, z: np.ndarray) -> np.ndarray:
        return np.asarray(z, dtype=np.float64)

    @property
    def normaliser(self) -> tuple[np.ndarray, np.ndarray]:
        frames = self.require_training_frames()
        return frames.mean(axis=0), np.maximum(frames.std(axis=0), STD_FLOOR)

    def decode_vjp(self, z: np.ndarray) -> tuple[np.ndarray, Callable[[np.ndarray], np.ndarray]]:
        mean, std = self.normaliser
        return (np.asarray(z, dtype=np.float64) - mean) / std, lambda g: np.asarray(g, dtype=np.float64) / std

    @classmethod
    def train(
        cls, data: TrainingData, config: TrainConfig, progress: Any = None, resume: Model | None = None
    ) -> BasicDMPModel:
        model = cls(
            config=config, skeleton=data.skeleton, channels=data.channels, fill_channels=data.fill_channels, fps=data.fps
        )  # fmt: skip
        fit_movements(model, data)
        return model
