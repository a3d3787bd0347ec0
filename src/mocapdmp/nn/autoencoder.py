"""The frame-wise autoencoder: joint channels to a small latent space and back.

Encoder ``C -> layers[0] -> ... -> layers[-1]`` (the last size is the
latent size, a linear code), decoder mirrored with a linear output. With
``mask_input`` the encoder also reads a 0/1 indicator per channel (1 =
observed), so it knows which inputs are missing instead of guessing from a
zero; with ``tied`` the decoder reuses the encoder's weights transposed.
With ``decoder_norm`` the first decoder layer's weight columns (one per
latent unit) are kept at unit norm, as the dictionary in sparse coding is:
otherwise an L1 penalty on the code can be met by shrinking the code and
growing those weights, without switching any unit off.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import torch
from torch import nn

from ..core.errors import ConfigError, UnknownNameError

ACTIVATIONS: dict[str, Callable[[torch.Tensor], torch.Tensor]] = {
    "tanh": torch.tanh,
    "softsign": nn.functional.softsign,
    "sin": torch.sin,
}


def get_activation(name: str) -> Callable[[torch.Tensor], torch.Tensor]:
    try:
        return ACTIVATIONS[name]
    except KeyError:
        raise UnknownNameError("activation", name, ACTIVATIONS) from None


class Autoencoder(nn.Module):
    """Encoder and mirrored decoder over tensors of shape (..., C).

    Parameters
    ----------
    n_channels : int
        Input (and output) size.
    layers : sequence of int
        Encoder layer sizes; the last one is the latent size.
    activation : str
        ``tanh``, ``softsign`` or ``sin`` (hidden layers; code and output are linear).
    tied : bool
        Decoder weights are the encoder's, transposed (separate biases).
    mask_input : bool
        The encoder takes ``(x * mask, mask)``: twice the inputs.
    decoder_norm : bool
        Keep each latent unit's column of the first decoder weight at unit norm
        (call :meth:`project` after every optimiser step).
    """

    def __init__(
        self,
        n_channels: int,
        layers: Sequence[int],
        *,
        activation: str = "tanh",
        tied: bool = False,
        mask_input: bool = False,
        decoder_norm: bool = False,
    ) -> None:
        super().__init__()
        if not layers:
            raise ConfigError("the autoencoder needs at least one layer (the latent size)")
        if any(int(n) < 1 for n in layers):
            raise ConfigError(f"layer sizes must be positive, got {list(layers)}")
        self.n_channels = int(n_channels)
        self.sizes = [int(n) for n in layers]
        self.act_name = activation
        self.act = get_activation(activation)
        self.tied = bool(tied)
        self.mask_input = bool(mask_input)
        self.decoder_norm = bool(decoder_norm)
        n_in = self.n_channels * (2 if mask_input else 1)
        dims = [n_in, *self.sizes]
        self.encoder = nn.ModuleList(nn.Linear(a, b) for a, b in zip(dims[:-1], dims[1:]))
        out_dims = [*reversed(self.sizes), self.n_channels]
        if tied:
            self.decoder_bias = nn.ParameterList(nn.Parameter(torch.zeros(b)) for b in out_dims[1:])
        else:
            self.decoder = nn.ModuleList(nn.Linear(a, b) for a, b in zip(out_dims[:-1], out_dims[1:]))
        self.input_scale = 1.0  # the research's test-time (1 - p) scaling of the first layer
        self.reset_parameters()

    @property
    def latent(self) -> int:
        return self.sizes[-1]

    def reset_parameters(self) -> None:
        for layer in self.encoder:
            nn.init.xavier_uniform_(layer.weight)
            nn.init.zeros_(layer.bias)
        if not self.tied:
            for layer in self.decoder:
                nn.init.xavier_uniform_(layer.weight)
                nn.init.zeros_(layer.bias)
        self.project()

    def first_decoder_weight(self) -> torch.Tensor:
        """The weight that maps the code to the first decoder layer, shape (hidden, latent).

        With ``tied`` it is a transposed view of the encoder's last weight.
        """
        return self.encoder[-1].weight.t() if self.tied else self.decoder[0].weight

    @torch.no_grad()
    def project(self) -> None:
        """Rescale the first decoder weight's columns to unit norm (with ``decoder_norm``; else nothing).

        The projection step of projected gradient descent: applied after each
        optimiser step it keeps the constraint exact, whatever the optimiser.
        """
        if not self.decoder_norm:
            return
        w = self.first_decoder_weight()
        w.div_(w.norm(dim=0, keepdim=True).clamp_min(1e-12))

    def encode(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        """Latent codes (..., latent) of frames (..., C); ``mask`` 1 where observed."""
        if self.mask_input:
            m = torch.ones_like(x) if mask is None else mask.to(x.dtype)
            h = torch.cat([x * m, m], dim=-1)
        else:
            h = x if mask is None else x * mask.to(x.dtype)
        for i, layer in enumerate(self.encoder):
            if i == 0 and self.input_scale != 1.0:
                h = nn.functional.linear(h, layer.weight * self.input_scale, layer.bias)
            else:
                h = layer(h)
            if i < len(self.encoder) - 1:
                h = self.act(h)
        return h

    def decode(self, z: torch.Tensor) -> torch.Tensor:
        """Frames (..., C) from latent codes (..., latent)."""
        h = z
        if self.tied:
            n = len(self.encoder)
            for k in range(n):
                layer = self.encoder[n - 1 - k]
                w = layer.weight
                if k == n - 1 and self.mask_input:
                    w = w[:, : self.n_channels]
                h = nn.functional.linear(h, w.t(), self.decoder_bias[k])
                if k < n - 1:
                    h = self.act(h)
            return h
        for i, layer in enumerate(self.decoder):
            h = layer(h)
            if i < len(self.decoder) - 1:
                h = self.act(h)
        return h

    def forward(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        return self.decode(self.encode(x, mask))
