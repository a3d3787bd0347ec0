"""Reconstruction methods by name (``mocapdmp reconstruct --method NAME``).

A new method is one new module with a :class:`~.method.Method` subclass and
one entry in the tuple below.
"""

from __future__ import annotations

from ...core.errors import UnknownNameError
from .baselines import PCA, Interp, Mean, Nearest
from .dae import DAE
from .latent import Latent
from .method import Method

METHODS: dict[str, type[Method]] = {cls.name: cls for cls in (Latent, DAE, Nearest, PCA, Mean, Interp)}

DEFAULT_METHOD = "latent"


def method_class(name: str) -> type[Method]:
    """The method registered as ``name``; unknown names list the valid ones."""
    try:
        return METHODS[name]
    except KeyError:
        raise UnknownNameError("method", name, METHODS) from None
