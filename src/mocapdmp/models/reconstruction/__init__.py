"""Reconstruction: fill the joints and frames a capture lost, with a trained model.

:class:`~.method.Method` is what every method implements (``fit`` to a
model, then ``fill``, with typed ``Options``); :data:`~.registry.METHODS`
names them; :func:`~.method.model_view` is the bookkeeping between a motion
and a model's channels. The service
:func:`mocapdmp.services.reconstruct.reconstruct` resolves what is missing,
runs a method and reports the error. Importing this package loads neither
torch nor the methods: :func:`~.registry.method_class` imports one when it
is used.
"""

from .registry import DEFAULT_METHOD, METHODS, method_class, register_method

__all__ = ["DEFAULT_METHOD", "METHODS", "method_class", "register_method"]
