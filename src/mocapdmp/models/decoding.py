"""The model's decoder as a differentiable torch function, for optimising in its latent space.

Reconstruction (``latent``) and the goal solver of generation both look for
latent values whose decoding matches given channel values.
"""

from __future__ import annotations

import numpy as np
import torch

from ..core.errors import ConfigError
from .base import Model
from .basic import BasicDMPModel
from .impute import fill_pca
from .neural import NeuralModel
from .pca import PCADMPModel


def bases_per_second(model: Model) -> float:
    """How densely the model's movements place their DMP bases (bases per second)."""
    rates = [mv.dmp.n_bases / max((mv.dmp.n_frames_ - 1) * mv.dt, 1e-9) for mv in model.movements.values()]
    return float(np.mean(rates)) if rates else 13.0


class Decoder:
    """The model's decoder in torch: from its DMP space ``Z`` (T, K) to normalised channels (T, C).

    ``mean`` and ``std`` undo the normalisation (channels in degrees =
    output * std + mean). For the per-joint model the DMP space is the
    channels themselves.
    """

    def __init__(self, model: Model) -> None:
        self.model = model
        if isinstance(model, NeuralModel):
            self.mean, self.std = model.mean_, model.std_
            self.net = model._net()
            self.fn = lambda z: self.net.decode(z)
        elif isinstance(model, PCADMPModel):
            self.mean, self.std = model.mean_, model.std_
            comps = torch.as_tensor(model.components_, dtype=torch.float32)
            self.fn = lambda z: z @ comps
        elif isinstance(model, BasicDMPModel):
            frames = model.training_frames
            if frames is None:
                raise ConfigError("a dmp model needs its training frames in the checkpoint for this")
            self.mean = frames.mean(axis=0)
            self.std = np.maximum(frames.std(axis=0), 1e-6)
            mean_t = torch.as_tensor(self.mean, dtype=torch.float32)
            std_t = torch.as_tensor(self.std, dtype=torch.float32)
            self.fn = lambda z: (z - mean_t) / std_t
        else:  # pragma: no cover - every registered kind is handled above
            raise ConfigError(f"{model.kind} models have no decoder to optimise through")

    def encode_start(self, values: np.ndarray, observed: np.ndarray) -> np.ndarray:
        if isinstance(self.model, NeuralModel):
            return self.model.encode(np.where(observed, values, np.nan), observed)
        filled = values if observed.all() else fill_pca(values, observed, self.model.training_frames)
        return self.model.encode(filled)
