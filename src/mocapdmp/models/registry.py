"""Model kinds by name (``mocapdmp train --model NAME``)."""

from __future__ import annotations

from ..core.checkpoint import Checkpoint
from ..core.errors import UnknownNameError
from .base import Model
from .basic import BasicDMPModel
from .neural import AEDMPModel, AEDMPObserverModel, AEModel
from .pca import PCADMPModel

MODELS: dict[str, type[Model]] = {
    cls.kind: cls for cls in (AEDMPModel, AEDMPObserverModel, AEModel, PCADMPModel, BasicDMPModel)
}


def model_class(name: str) -> type[Model]:
    """The model class registered as ``name``; unknown names list the valid ones."""
    try:
        return MODELS[name]
    except KeyError:
        raise UnknownNameError("model", name, MODELS) from None


def model_from_checkpoint(checkpoint: Checkpoint) -> Model:
    return model_class(checkpoint.kind).from_checkpoint(checkpoint)
