"""The linear baseline: PCA to the latent size, DMPs on the components."""

from __future__ import annotations

from dataclasses import dataclass, field
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

from ..core.channels import STD_FLOOR

from ..core.checkpoint import Checkpoint
from ..core.errors import ConfigError
from .base import Model
from .basic import fit_movements
from .config import TrainConfig
from .data import TrainingData


@dataclass
class PCADMPModel(Model):
    """Normalised channels projected on their first ``latent`` principal components.

    Attributes
    ----------
    mean_, std_ : ndarray, shape (C,)
        The shared normaliser.
    components_ : ndarray, shape (K, C)
        Principal axes (rows), in normalised units.
    """

    kind: ClassVar[str] = "pca-dmp"

    mean_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    std_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    components_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]

    def encode(self, values: np.ndarray) -> np.ndarray:
        return ((np.asarray(values, dtype=np.float64) - self.mean_) / self.std_) @ self.components_.T

    def decode(self, z: np.ndarray) -> np.ndarray:
        return (np.asarray(z, dtype=np.float64) @ self.components_) * self.std_ + self.mean_

    @property
    def normaliser(self) -> tuple[np.ndarray, np.ndarray]:
        return self.mean_, self.std_

    def decode_vjp(self, z: np.ndarray) -> tuple[np.ndarray, Callable[[np.ndarray], np.ndarray]]:
        W = self.components_
        return np.asarray(z, dtype=np.float64) @ W, lambda g: np.asarray(g, dtype=np.float64) @ W.T

    def extra_params(self) -> dict[str, np.ndarray]:
        return {"components": self.components_}

    def extra_normaliser(self) -> dict[str, np.ndarray]:
        return {"mean": self.mean_, "std": self.std_}

    @classmethod
    def _restore(cls, checkpoint: Checkpoint, base: dict[str, Any]) -> Model:
        return cls(
            **base,
            mean_=np.asarray(checkpoint.normaliser["mean"]),
            std_=np.asarray(checkpoint.normaliser["std"]),
            components_=np.asarray(checkpoint.params["components"]),
        )

    @classmethod
    def train(cls, data: TrainingData, config: TrainConfig, progress: Any = None, resume: Model | None = None) -> PCADMPModel:
        C = len(data.channels)
        if not 1 <= config.latent <= C:
            raise ConfigError(f"--latent must be between 1 and the {C} modelled channels, got {config.latent}")
        pooled = np.concatenate([lab.demos.reshape(-1, C) for lab in data.labels])
        mean = pooled.mean(axis=0)
        std = np.maximum(pooled.std(axis=0), STD_FLOOR)
        _, _, vt = np.linalg.svd((pooled - mean) / std, full_matrices=False)
        model = cls(
            config=config, skeleton=data.skeleton, channels=data.channels, fill_channels=data.fill_channels,
            fps=data.fps, mean_=mean, std_=std, components_=vt[: config.latent],
        )  # fmt: skip
        fit_movements(model, data)
        return model
