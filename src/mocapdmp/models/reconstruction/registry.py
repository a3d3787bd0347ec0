"""Reconstruction methods by name (``mocapdmp reconstruct --method NAME``).

A new method is one new module with a :class:`~.method.Method` subclass and
one line in :data:`METHODS` (or, from outside the package, one call to
:func:`register_method`). Listing the methods (``--help``) does not load torch.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ...core.registry import Registry

if TYPE_CHECKING:
    from .method import Method

METHODS = Registry("method", "name", {
    "latent": "mocapdmp.models.reconstruction.latent:Latent",
    "dae": "mocapdmp.models.reconstruction.dae:DAE",
    "nearest": "mocapdmp.models.reconstruction.baselines:Nearest",
    "pca": "mocapdmp.models.reconstruction.baselines:PCA",
    "mean": "mocapdmp.models.reconstruction.baselines:Mean",
    "interp": "mocapdmp.models.reconstruction.baselines:Interp",
})  # fmt: skip
"""Registered methods: name -> ``module:Class``."""

DEFAULT_METHOD = "latent"

register_method = METHODS.register


def method_class(name: str) -> type[Method]:
    """The method registered as ``name``; unknown names list the valid ones."""
    return METHODS.load(name)
