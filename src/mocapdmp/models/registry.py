"""Model kinds by name (``mocapdmp train --model NAME``).

A new model kind is one new module with a :class:`~.base.Model` subclass
and one line in :data:`KINDS` (or, from outside the package, one call to
:func:`register_model`). The table names modules rather than importing
them, so listing the kinds (``--help``) does not load torch.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from ..core.checkpoint import Checkpoint
from ..core.errors import UnknownNameError

if TYPE_CHECKING:
    from .base import Model

KINDS: dict[str, str] = {
    "aedmp": "mocapdmp.models.neural:AEDMPModel",
    "aedmp-observer": "mocapdmp.models.neural:AEDMPObserverModel",
    "ae": "mocapdmp.models.neural:AEModel",
    "pca-dmp": "mocapdmp.models.pca:PCADMPModel",
    "dmp": "mocapdmp.models.basic:BasicDMPModel",
}
"""Registered kinds: name -> ``module:Class``."""


def register_model(cls: type[Model]) -> type[Model]:
    """Register a model class under its ``kind`` (usable as a class decorator)."""
    KINDS[cls.kind] = f"{cls.__module__}:{cls.__qualname__}"
    return cls


def model_kinds() -> tuple[str, ...]:
    """The registered kind names, without importing them."""
    return tuple(KINDS)


def model_class(name: str) -> type[Model]:
    """The model class registered as ``name``; unknown names list the valid ones."""
    try:
        module, _, attr = KINDS[name].partition(":")
    except KeyError:
        raise UnknownNameError("model", name, KINDS) from None
    cls = getattr(importlib.import_module(module), attr)
    assert cls.kind == name, f"{KINDS[name]} registers kind {cls.kind!r}, not {name!r}"
    return cls


def model_from_checkpoint(checkpoint: Checkpoint) -> Model:
    return model_class(checkpoint.kind).from_checkpoint(checkpoint)
