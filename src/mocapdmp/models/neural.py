"""The autoencoder models: ``ae``, ``aedmp-observer`` and ``aedmp`` (AE-DMP).

All three share one frame-wise autoencoder over the normalised joint
channels and keep one DMP per movement in its latent space; they differ in
what training optimises (:mod:`.training` trains them):

``ae``
    Reconstruction only; the latent DMPs are fitted afterwards.
``aedmp-observer`` (the research's "non-integrated")
    Reconstruction plus ``lambda`` times the forcing-term error of the
    latent DMP (relative to the target force), so the latent trajectories
    become easy for the DMP to represent.
``aedmp`` (the research's "integrated", the default model)
    The DMP is a layer between encoder and decoder: the decoder learns from
    what the DMP produces (a free rollout by default, or the research's
    one-step prediction), plus the plain reconstruction so that encoding a
    frame stays meaningful.

Every loss can add ``mu`` times the mean absolute latent value
(``--sparsity``), and the encoder can be trained on corrupted inputs
(``--noise``): the denoising variants.

A trained model runs its network in numpy (:class:`~mocapdmp.nn.forward.FrozenAutoencoder`),
its decoder's gradient included: loading a checkpoint, generating, goal
poses and reconstruction import no torch. The torch module is built from
the same weights only to train on (``--resume``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..core.checkpoint import DEFAULT_HIDDEN, Checkpoint  # DEFAULT_HIDDEN: the checkpoint reader checks against it too
from ..core.naming import resolve_groups
from ..core.progress import Progress
from ..core.skeleton import Skeleton
from ..nn.forward import FrozenAutoencoder
from .base import Model
from .config import TrainConfig
from .data import TrainingData

if TYPE_CHECKING:
    from ..nn import Autoencoder


def limb_groups(channels: tuple[str, ...], skeleton: Skeleton) -> list[list[str]]:
    """What ``--noise limbs`` drops: every bone (BVH joint) with modelled channels, and every named group.

    The groups resolve on the skeleton's naming scheme (:func:`mocapdmp.core.naming.resolve_groups`);
    on a skeleton of no known scheme only single joints are dropped.
    """
    out: list[list[str]] = []
    for bone in skeleton.bone_names:
        chans = [c for c in channels if c.split(".", 1)[0] == bone]
        if chans:
            out.append(chans)
    for joints in resolve_groups(skeleton).groups.values():
        chans = [c for c in channels if c.split(".", 1)[0] in joints]
        if chans:
            out.append(chans)
    return out


@dataclass
class NeuralModel(Model):
    """Base of the autoencoder models: the network, its normaliser, the training loop.

    The network is ``weights`` (its state dict as arrays, from a checkpoint)
    or ``network`` (the torch module training made); each is derived from the
    other when needed.
    """

    kind: ClassVar[str] = ""
    masked_encoding: ClassVar[bool] = True
    uses_layer: ClassVar[bool] = False
    uses_force: ClassVar[bool] = False

    network: Autoencoder | None = None
    weights: dict[str, np.ndarray] | None = field(default=None, repr=False)
    mean_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    std_: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    layer_params: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    optimizer_state: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    interrupted: bool = False
    steps_done: int = 0
    _forward: FrozenAutoencoder | None = field(default=None, init=False, repr=False, compare=False)

    # -- the network ------------------------------------------------------------
    def forward(self) -> FrozenAutoencoder:
        """The network's forward pass in numpy (float32, as the torch module computes it)."""
        if self._forward is None:
            if self.network is not None:
                self._forward = FrozenAutoencoder.of(self.network)
            else:
                assert self.weights is not None, "a neural model needs its network or its weights"
                opts = network_options(self.config, len(self.channels))
                self._forward = FrozenAutoencoder(
                    n_channels=len(self.channels), layers=opts["layers"], state=self.weights,
                    activation=opts["activation"], tied=opts["tied"], mask_input=opts["mask_input"],
                    input_scale=opts["input_scale"],
                )  # fmt: skip
        return self._forward

    def _net(self) -> Autoencoder:
        """The torch module (built from :attr:`weights` on first use: this imports torch)."""
        if self.network is None:
            from .training import torch_network

            self.network = torch_network(self.config, len(self.channels), self.forward().state)
        return self.network

    # -- the latent space ----------------------------------------------------
    def normalise(self, values: np.ndarray) -> np.ndarray:
        return (np.asarray(values, dtype=np.float64) - self.mean_) / self.std_

    def denormalise(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x, dtype=np.float64) * self.std_ + self.mean_

    def encode(self, values: np.ndarray) -> np.ndarray:
        """Latent codes (..., K) of channel values (..., C); NaN values count as missing."""
        return self.encode_observed(values, np.isfinite(values))

    def encode_observed(self, values: np.ndarray, observed: np.ndarray) -> np.ndarray:
        """Latent codes of frames with missing entries, given to the encoder as it was trained to see them.

        Missing values are zero in normalised space, with the indicator input
        off where the model has one.
        """
        x = self.normalise(values)
        m = np.asarray(observed, dtype=bool) & np.isfinite(x)
        x = np.where(m, x, 0.0)
        net = self.forward()
        return net.encode(x, m if (net.mask_input or not m.all()) else None).astype(np.float64)

    def decode(self, z: np.ndarray) -> np.ndarray:
        return self.denormalise(self.forward().decode(z))

    def decode_vjp(self, z: np.ndarray) -> tuple[np.ndarray, Callable[[np.ndarray], np.ndarray]]:
        return self.forward().decode_vjp(z)

    @property
    def normaliser(self) -> tuple[np.ndarray, np.ndarray]:
        return self.mean_, self.std_

    # -- checkpoints ----------------------------------------------------------
    def extra_params(self) -> dict[str, np.ndarray]:
        out = {f"network.{k}": v for k, v in self.forward().state.items()}
        out.update({f"layer.{k}": v for k, v in self.layer_params.items()})
        out.update({f"optimizer.{k}": v for k, v in self.optimizer_state.items()})
        out["steps_done"] = np.array(self.steps_done)
        return out

    def extra_normaliser(self) -> dict[str, np.ndarray]:
        return {"mean": self.mean_, "std": self.std_}

    @classmethod
    def _restore(cls, checkpoint: Checkpoint, base: dict[str, Any]) -> Model:
        model = cls(
            **base,
            weights={k[len("network.") :]: v for k, v in checkpoint.params.items() if k.startswith("network.")},
            mean_=np.asarray(checkpoint.normaliser["mean"]),
            std_=np.asarray(checkpoint.normaliser["std"]),
            layer_params={k[len("layer.") :]: v for k, v in checkpoint.params.items() if k.startswith("layer.")},
            optimizer_state={k[len("optimizer.") :]: v for k, v in checkpoint.params.items() if k.startswith("optimizer.")},
            steps_done=int(checkpoint.params.get("steps_done", np.array(0))),
        )
        model.forward()  # weights that do not fit the configured network: one error now
        return model

    # -- training ---------------------------------------------------------------
    @classmethod
    def train(
        cls, data: TrainingData, config: TrainConfig, progress: Progress | None = None, resume: Model | None = None
    ) -> NeuralModel:
        from .training import train

        return train(cls, data, config, progress, resume)


def network_layers(config: TrainConfig) -> tuple[int, ...]:
    return tuple(config.layers) if config.layers else (*DEFAULT_HIDDEN, config.latent)




def network_options(config: TrainConfig, n_channels: int) -> dict[str, Any]:
    """The autoencoder ``config`` describes, as :class:`~mocapdmp.nn.Autoencoder`'s arguments plus ``input_scale``."""
    return {
        "layers": network_layers(config),
        "activation": config.activation,
        "tied": config.tied,
        "mask_input": config.noise is not None and config.noise_input == "indicator",
        "decoder_norm": config.decoder_norm,
        # the research's test-time (1 - p) scaling of the first layer
        "input_scale": 1.0 - config.noise_level if config.noise == "masking" and config.noise_input == "research" else 1.0,
    }


@dataclass
class AEModel(NeuralModel):
    kind: ClassVar[str] = "ae"


@dataclass
class AEDMPObserverModel(NeuralModel):
    kind: ClassVar[str] = "aedmp-observer"
    uses_force: ClassVar[bool] = True


@dataclass
class AEDMPModel(NeuralModel):
    kind: ClassVar[str] = "aedmp"
    uses_layer: ClassVar[bool] = True


__all__ = ["AEDMPModel", "AEDMPObserverModel", "AEModel", "NeuralModel", "limb_groups", "network_layers", "network_options"]
