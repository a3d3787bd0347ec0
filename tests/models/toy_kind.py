"""A toy model kind, written the way a newcomer adds one: this file plus one registration line.

``toy-scaled``: one DMP per channel on the standardised channels (the
per-joint model in normalised units). Its encoder and decoder are affine,
so the tests can check every generic path (checkpoints, generation, goal
solving, reconstruction) against known answers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from mocapdmp.core.checkpoint import Checkpoint
from mocapdmp.models.base import Model
from mocapdmp.models.basic import fit_movements
from mocapdmp.models.config import TrainConfig
from mocapdmp.models.data import TrainingData


@dataclass
class ToyScaledModel(Model):
    kind: ClassVar[str] = "toy-scaled"

    mean_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    std_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]

    def encode(self, values: np.ndarray) -> np.ndarray:
        return (np.asarray(values, dtype=np.float64) - self.mean_) / self.std_

    def decode(self, z: np.ndarray) -> np.ndarray:
        return np.asarray(z, dtype=np.float64) * self.std_ + self.mean_

    def decode_vjp(self, z: np.ndarray):  # type: ignore[no-untyped-def]
        return np.asarray(z, dtype=np.float64), lambda g: np.asarray(g, dtype=np.float64)

    @property
    def normaliser(self) -> tuple[np.ndarray, np.ndarray]:
        return self.mean_, self.std_

    def extra_normaliser(self) -> dict[str, np.ndarray]:
        return {"mean": self.mean_, "std": self.std_}

    @classmethod
    def _restore(cls, checkpoint: Checkpoint, base: dict[str, Any]) -> Model:
        return cls(**base, mean_=np.asarray(checkpoint.normaliser["mean"]), std_=np.asarray(checkpoint.normaliser["std"]))

    @classmethod
    def train(cls, data: TrainingData, config: TrainConfig, progress: Any = None, resume: Model | None = None) -> Model:
        frames = data.frames
        model = cls(config=config, skeleton=data.skeleton, channels=data.channels, fill_channels=data.fill_channels,
                    fps=data.fps, mean_=frames.mean(axis=0), std_=np.maximum(frames.std(axis=0), 1e-6))  # fmt: skip
        fit_movements(model, data)
        return model
