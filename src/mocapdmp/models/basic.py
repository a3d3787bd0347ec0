"""The per-joint "Basic DMP" model: one DMP per modelled channel (50 on CMU subject 35)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..core.channels import STD_FLOOR

from ..dmp import DiscreteDMP, RhythmicDMP
from .base import DMP, Model, Movement
from .config import TrainConfig
from .data import LabelData, TrainingData

if TYPE_CHECKING:
    import torch


def make_dmp(config: TrainConfig) -> DMP:
    """An unfitted DMP (discrete or rhythmic) with the config's settings."""
    if config.rhythmic:
        return RhythmicDMP(
            n_bases=config.n_bases, alpha=config.alpha, period=config.period, width=config.width,
            fit=config.fit, regularization=config.regularization,
        )  # fmt: skip
    return DiscreteDMP(
        n_bases=config.n_bases, alpha=config.alpha, width=config.width, fit=config.fit,
        scaled=config.scaled, regularization=config.regularization,
    )  # fmt: skip


def fit_movement(config: TrainConfig, lab: LabelData, z: np.ndarray) -> Movement:
    """Fit a movement's DMP to its demonstrations in the model's space, ``z`` (D, T, K)."""
    return Movement(label=lab.label, dmp=make_dmp(config).fit_demos(z, lab.dt), fill=lab.fill, names=lab.names)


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

    def decode_torch(self, z: torch.Tensor) -> torch.Tensor:
        import torch

        mean, std = (torch.as_tensor(a, dtype=z.dtype, device=z.device) for a in self.normaliser)
        return (z - mean) / std

    @classmethod
    def train(
        cls, data: TrainingData, config: TrainConfig, progress: Any = None, resume: Model | None = None
    ) -> BasicDMPModel:
        movements = {lab.label: fit_movement(config, lab, lab.demos) for lab in data.labels}
        return cls(
            config=config, skeleton=data.skeleton, channels=data.channels, fill_channels=data.fill_channels,
            fps=data.fps, movements=movements,
        )  # fmt: skip
