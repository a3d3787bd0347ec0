"""The neural models' networks: torch modules that see only tensors ``(batch, time, channels)``,
and (:mod:`.forward`) the trained autoencoder's forward pass in numpy.

The torch modules load on first use, so that a command which only runs a
trained model (``generate``, ``evaluate``, ...) never imports torch.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .autoencoder import ACTIVATIONS, Autoencoder
    from .layers import LAYER_MODES, WEIGHT_MODES, LatentDMP
    from .noise import NOISES, corrupt, group_matrix

_WHERE = {
    "ACTIVATIONS": "autoencoder", "Autoencoder": "autoencoder",
    "LAYER_MODES": "layers", "WEIGHT_MODES": "layers", "LatentDMP": "layers",
    "NOISES": "noise", "corrupt": "noise", "group_matrix": "noise",
}  # fmt: skip


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)


__all__ = ["ACTIVATIONS", "LAYER_MODES", "NOISES", "WEIGHT_MODES", "Autoencoder", "LatentDMP", "corrupt", "group_matrix"]
