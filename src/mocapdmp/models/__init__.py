"""Trainable models: DMPs per joint, in a PCA space, or in an autoencoder's latent space (AE-DMP).

This layer sits between the torch modules (:mod:`mocapdmp.nn`) and the
services: it knows about motions and checkpoints as data, never about files.
The names below load on first use, so importing the configuration (as the
CLI does to build its options) does not import torch.
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "Model": "mocapdmp.models.base",
    "Movement": "mocapdmp.models.base",
    "Reproduction": "mocapdmp.models.base",
    "TrainConfig": "mocapdmp.models.config",
    "TrainingData": "mocapdmp.models.data",
    "prepare": "mocapdmp.models.data",
    "KINDS": "mocapdmp.models.registry",
    "model_class": "mocapdmp.models.registry",
    "model_from_checkpoint": "mocapdmp.models.registry",
    "model_kinds": "mocapdmp.models.registry",
    "register_model": "mocapdmp.models.registry",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'mocapdmp.models' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)


__all__ = list(_LAZY)
