"""Reconstruction methods by name (``mocapdmp reconstruct --method NAME``).

A new method is one new module with a :class:`~.method.Method` subclass and
one line in :data:`METHODS` (or, from outside the package, one call to
:func:`register_method`). The table names modules rather than importing
them, so listing the methods (``--help``) does not load torch.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from ...core.errors import UnknownNameError

if TYPE_CHECKING:
    from .method import Method

METHODS: dict[str, str] = {
    "latent": "mocapdmp.models.reconstruction.latent:Latent",
    "dae": "mocapdmp.models.reconstruction.dae:DAE",
    "nearest": "mocapdmp.models.reconstruction.baselines:Nearest",
    "pca": "mocapdmp.models.reconstruction.baselines:PCA",
    "mean": "mocapdmp.models.reconstruction.baselines:Mean",
    "interp": "mocapdmp.models.reconstruction.baselines:Interp",
}
"""Registered methods: name -> ``module:Class``."""

DEFAULT_METHOD = "latent"


def register_method(cls: type[Method]) -> type[Method]:
    """Register a method class under its ``name`` (usable as a class decorator)."""
    METHODS[cls.name] = f"{cls.__module__}:{cls.__qualname__}"
    return cls


def method_class(name: str) -> type[Method]:
    """The method registered as ``name``; unknown names list the valid ones."""
    try:
        module, _, attr = METHODS[name].partition(":")
    except KeyError:
        raise UnknownNameError("method", name, METHODS) from None
    cls = getattr(importlib.import_module(module), attr)
    assert cls.name == name, f"{METHODS[name]} registers method {cls.name!r}, not {name!r}"
    return cls
