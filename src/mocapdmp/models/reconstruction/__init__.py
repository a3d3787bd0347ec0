"""Reconstruction: fill the joints and frames a capture lost, with a trained model.

:class:`Method` is what every method implements (``fit`` to a model, then
``fill``, with typed ``Options``); :data:`METHODS` names them;
:func:`model_view` is the bookkeeping between a motion and a model's
channels. The service :func:`mocapdmp.services.reconstruct.reconstruct`
resolves what is missing, runs a method and reports the error.
"""

from .method import Filled, Method, ModelView, NoOptions, model_view
from .registry import DEFAULT_METHOD, METHODS, method_class

__all__ = ["DEFAULT_METHOD", "METHODS", "Filled", "Method", "ModelView", "NoOptions", "method_class", "model_view"]
