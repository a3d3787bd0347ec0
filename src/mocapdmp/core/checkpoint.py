"""A trained model as data: what a checkpoint file holds.

Models turn themselves into a :class:`Checkpoint` and back; only
:mod:`mocapdmp.io.checkpoint` knows how it is laid out in HDF5. Everything
is arrays, numbers, strings and a JSON-able config: no code, no pickle.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .rotations import RotationCoding
from .skeleton import Skeleton

Scalar = int | float | str | bool

DEFAULT_HIDDEN = (60, 42, 25)
"""Hidden layers when the configuration gives no ``layers``: the research's best network, 60,42,25,latent."""


def network_shapes(n_channels: int, layers: Sequence[int], *, tied: bool, mask_input: bool) -> dict[str, tuple[int, ...]]:
    """The arrays of an autoencoder (:class:`mocapdmp.nn.Autoencoder`'s state dict): name -> shape.

    The encoder maps ``n_channels`` inputs (twice as many with the indicator
    input, ``mask_input``) through ``layers`` (the last is the latent size);
    the decoder mirrors it back to ``n_channels``; a ``tied`` decoder has
    only biases (it reuses the encoder's weights).
    """
    dims = [n_channels * (2 if mask_input else 1), *layers]
    out: dict[str, tuple[int, ...]] = {}
    for i, (a, b) in enumerate(zip(dims[:-1], dims[1:])):
        out[f"encoder.{i}.weight"], out[f"encoder.{i}.bias"] = (b, a), (b,)
    back = [*reversed(layers), n_channels]
    for i, (a, b) in enumerate(zip(back[:-1], back[1:])):
        if tied:
            out[f"decoder_bias.{i}"] = (b,)
        else:
            out[f"decoder.{i}.weight"], out[f"decoder.{i}.bias"] = (b, a), (b,)
    return out



@dataclass(frozen=True)
class MovementState:
    """What a model learned about one movement (label).

    Attributes
    ----------
    label : str
    arrays : dict of str to ndarray
        E.g. ``weights`` (n_bases, n_dims), ``goal``, ``y0``, ``yd0`` (n_dims,),
        ``fill`` (values of the non-modelled channels).
    attrs : dict of str to scalar
        E.g. ``n_frames``, ``dt``, ``period``, ``n_demos``.
    """

    label: str
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    attrs: dict[str, Scalar] = field(default_factory=dict)


@dataclass(frozen=True)
class Checkpoint:
    """Everything needed to rebuild a trained model.

    Attributes
    ----------
    kind : str
        The model's registry name (``dmp``, ``aedmp``, ...).
    config : dict
        The training configuration (JSON-able).
    skeleton : Skeleton
    channels : tuple of str
        The modelled channels.
    fill_channels : tuple of str
        The other channels of the skeleton, filled from ``fill`` on output.
    fps : float
        The frame rate the model works at.
    params : dict of str to ndarray
        Network weights (one array per parameter) and other learned arrays.
    movements : tuple of MovementState
    normaliser : dict of str to ndarray
        ``mean`` and ``std`` of the modelled channels, if the model normalises.
    history : dict of str to ndarray
        Loss components per training step.
    coding : RotationCoding or None
        How the model codes joint rotations (BVH skeletons: every joint's
        Euler channels as a rotation vector, :mod:`mocapdmp.core.rotations`);
        ``channels`` then holds the coded channels. None: the channels are
        the skeleton's own (ASF).
    """

    kind: str
    config: dict[str, Any]
    skeleton: Skeleton
    channels: tuple[str, ...]
    fill_channels: tuple[str, ...]
    fps: float
    params: dict[str, np.ndarray] = field(default_factory=dict)
    movements: tuple[MovementState, ...] = ()
    normaliser: dict[str, np.ndarray] = field(default_factory=dict)
    history: dict[str, np.ndarray] = field(default_factory=dict)
    coding: RotationCoding | None = None

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(m.label for m in self.movements)
