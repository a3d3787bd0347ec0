"""Model kinds by name (``mocapdmp train --model NAME``).

A new model kind is one new module with a :class:`~.base.Model` subclass
and one line in :data:`KINDS` (or, from outside the package, one call to
:func:`register_model`). Listing the kinds (``--help``) does not load torch.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..core.checkpoint import Checkpoint
from ..core.registry import Registry

if TYPE_CHECKING:
    from .base import Model

KINDS = Registry("model", "kind", {
    "aedmp": "mocapdmp.models.neural:AEDMPModel",
    "aedmp-observer": "mocapdmp.models.neural:AEDMPObserverModel",
    "ae": "mocapdmp.models.neural:AEModel",
    "pca-dmp": "mocapdmp.models.pca:PCADMPModel",
    "dmp": "mocapdmp.models.basic:BasicDMPModel",
})  # fmt: skip
"""Registered kinds: name -> ``module:Class``."""

register_model = KINDS.register


def model_kinds() -> tuple[str, ...]:
    """The registered kind names, without importing them."""
    return tuple(KINDS)


def model_class(name: str) -> type[Model]:
    """The model class registered as ``name``; unknown names list the valid ones."""
    return KINDS.load(name)


def model_from_checkpoint(checkpoint: Checkpoint) -> Model:
    return model_class(checkpoint.kind).from_checkpoint(checkpoint)
