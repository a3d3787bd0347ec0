"""Trainable models: DMPs per joint, in a PCA space, or in an autoencoder's latent space (AE-DMP).

This layer sits between the torch modules (:mod:`mocapdmp.nn`) and the
services: it knows about motions and checkpoints as data, never about files.
"""

from .base import Model, Movement, Reproduction
from .config import TrainConfig
from .data import TrainingData, prepare
from .registry import MODELS, model_class, model_from_checkpoint

__all__ = ["MODELS", "Model", "Movement", "Reproduction", "TrainConfig", "TrainingData", "model_class", "model_from_checkpoint", "prepare"]
