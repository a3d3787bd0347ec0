"""The trained autoencoder's forward pass in numpy, from its state dict.

Running a trained model (``generate``, goal poses included, ``evaluate``,
``interpolate``, ``plot``, ``reconstruct``) needs only the network's
forward pass and, for the solvers, its decoder's gradient: a few small
matrix products. Doing them in numpy spares those commands importing torch
(about 1.5 s of every start on a laptop). The
arithmetic is :class:`~.autoencoder.Autoencoder`'s, in the same float32:
tests/nn/test_forward.py holds the two equal to float32 rounding for every
option (activation, tied weights, mask input, input scale).

This module imports numpy only.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from ..core.checkpoint import network_shapes
from ..core.errors import DataError, UnknownNameError

ACTIVATION_NAMES = ("tanh", "softsign", "sin")


def _softsign(x: np.ndarray) -> np.ndarray:
    return x / (1.0 + np.abs(x))


_ACTIVATIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {"tanh": np.tanh, "softsign": _softsign, "sin": np.sin}

# each activation's derivative, from its input a and output h = act(a)
_SLOPES: dict[str, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
    "tanh": lambda a, h: 1.0 - h * h,
    "softsign": lambda a, h: 1.0 / (1.0 + np.abs(a)) ** 2,
    "sin": lambda a, h: np.cos(a),
}


@dataclass(frozen=True)
class FrozenAutoencoder:
    """An :class:`~.autoencoder.Autoencoder`'s encode and decode, on its weights as numpy arrays.

    Parameters are those of the torch module (``layers`` the encoder sizes,
    the last the latent size) plus ``state``, its ``state_dict()`` as arrays,
    and ``input_scale``, the research's test-time scaling of the first layer.
    """

    n_channels: int
    layers: tuple[int, ...]
    state: Mapping[str, np.ndarray]
    activation: str = "tanh"
    tied: bool = False
    mask_input: bool = False
    input_scale: float = 1.0

    def __post_init__(self) -> None:
        if self.activation not in _ACTIVATIONS:
            raise UnknownNameError("activation", self.activation, ACTIVATION_NAMES)
        want = network_shapes(self.n_channels, self.layers, tied=self.tied, mask_input=self.mask_input)
        missing, extra = sorted(set(want) - set(self.state)), sorted(set(self.state) - set(want))
        if missing or extra:
            raise DataError(
                "the network weights do not fit the network its config describes "
                f"(missing: {', '.join(missing) or 'none'}; unexpected: {', '.join(extra) or 'none'})"
            )
        for name, shape in want.items():
            if tuple(np.shape(self.state[name])) != shape:
                raise DataError(
                    f"the network weight {name} should have shape {shape} (the network its config describes), "
                    f"got {tuple(np.shape(self.state[name]))}"
                )
        object.__setattr__(self, "state", {k: np.asarray(v, dtype=np.float32) for k, v in self.state.items()})

    @classmethod
    def of(cls, net: object) -> FrozenAutoencoder:
        """The numpy forward pass of a torch :class:`~.autoencoder.Autoencoder` (its weights copied)."""
        state = {k: v.detach().cpu().numpy() for k, v in net.state_dict().items()}  # type: ignore[attr-defined]
        return cls(
            n_channels=net.n_channels, layers=tuple(net.sizes), state=state, activation=net.act_name,  # type: ignore[attr-defined]
            tied=net.tied, mask_input=net.mask_input, input_scale=float(net.input_scale),  # type: ignore[attr-defined]
        )  # fmt: skip

    @property
    def latent(self) -> int:
        return self.layers[-1]

    def encode(self, x: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """Latent codes (..., latent) of normalised frames (..., C), float32; ``mask`` 1 where observed."""
        x = np.asarray(x, dtype=np.float32)
        if self.mask_input:
            m = np.ones_like(x) if mask is None else np.asarray(mask, dtype=np.float32)
            h = np.concatenate([x * m, m], axis=-1)
        else:
            h = x if mask is None else x * np.asarray(mask, dtype=np.float32)
        act = _ACTIVATIONS[self.activation]
        n = len(self.layers)
        for i in range(n):
            w = self.state[f"encoder.{i}.weight"]
            if i == 0 and self.input_scale != 1.0:
                w = w * np.float32(self.input_scale)
            h = h @ w.T + self.state[f"encoder.{i}.bias"]
            if i < n - 1:
                h = act(h)
        return h

    def decoder_layers(self, dtype: type = np.float32) -> list[tuple[np.ndarray, np.ndarray]]:
        """The decoder as ``(W, b)`` per layer, applied as ``h @ W + b`` (activation between layers), in ``dtype``."""
        n = len(self.layers)
        out = []
        for k in range(n):
            if self.tied:
                w = self.state[f"encoder.{n - 1 - k}.weight"]  # (out, in): the transpose maps back
                if k == n - 1 and self.mask_input:
                    w = w[:, : self.n_channels]
                b = self.state[f"decoder_bias.{k}"]
            else:
                w, b = self.state[f"decoder.{k}.weight"].T, self.state[f"decoder.{k}.bias"]
            out.append((np.asarray(w, dtype=dtype), np.asarray(b, dtype=dtype)))
        return out

    def _decode(
        self, z: np.ndarray, dtype: type, slopes: list[np.ndarray] | None = None
    ) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
        """The decoder's pass in ``dtype`` and its layers; each hidden layer's activation slope appended to ``slopes``."""
        act, slope = _ACTIVATIONS[self.activation], _SLOPES[self.activation]
        layers = self.decoder_layers(dtype)
        h = np.asarray(z, dtype=dtype)
        for k, (w, b) in enumerate(layers):
            a = h @ w + b
            if k == len(layers) - 1:
                return a, layers
            h = act(a)
            if slopes is not None:
                slopes.append(slope(a, h))
        raise AssertionError("an autoencoder has at least one layer")

    def decode(self, z: np.ndarray) -> np.ndarray:
        """Normalised frames (..., C) of latent codes (..., latent), float32."""
        return self._decode(z, np.float32)[0]

    def decode_vjp(self, z: np.ndarray) -> tuple[np.ndarray, Callable[[np.ndarray], np.ndarray]]:
        """:meth:`decode` in float64 at ``z`` (..., latent), and its vector-Jacobian product.

        Returns ``(x, pullback)``: ``pullback(g)`` is the gradient with respect
        to ``z`` of ``sum(g * x)``, for ``g`` of the shape of ``x``.
        """
        slopes: list[np.ndarray] = []
        x, layers = self._decode(z, np.float64, slopes)

        def pullback(g: np.ndarray) -> np.ndarray:
            g = np.asarray(g, dtype=np.float64)
            for k in range(len(layers) - 1, -1, -1):
                if k < len(layers) - 1:
                    g = g * slopes[k]
                g = g @ layers[k][0].T
            return g

        return x, pullback

    def decoder_jacobian(self) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray | None]]:
        """``jac(z, tangent=True) -> (x, J)``: the decoder at one latent ``z`` (latent,) in float64 and its Jacobian.

        ``J`` (C, latent) is carried forward through the layers (``latent``
        columns; ``tangent=False`` skips it and returns ``(x, None)``). The
        layers are converted to float64 once, here: for callers that decode
        one frame at a time (the online tracker).
        """
        layers = self.decoder_layers(np.float64)
        act, slope = _ACTIVATIONS[self.activation], _SLOPES[self.activation]
        eye = np.eye(self.latent)
        last = len(layers) - 1

        def jac(z: np.ndarray, tangent: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
            h = np.asarray(z, dtype=np.float64)
            T = eye if tangent else None
            for k, (w, b) in enumerate(layers):
                a = h @ w + b
                if T is not None:
                    T = T @ w
                if k == last:
                    return a, None if T is None else T.T
                h = act(a)
                if T is not None:
                    T = T * slope(a, h)
            raise AssertionError("an autoencoder has at least one layer")

        return jac


__all__ = ["ACTIVATION_NAMES", "FrozenAutoencoder"]
