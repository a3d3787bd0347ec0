"""Torch modules for the neural models; they see only tensors ``(batch, time, channels)``."""

from .autoencoder import ACTIVATIONS, Autoencoder
from .layers import LAYER_MODES, WEIGHT_MODES, LatentDMP
from .noise import NOISES, corrupt, group_matrix

__all__ = ["ACTIVATIONS", "LAYER_MODES", "NOISES", "WEIGHT_MODES", "Autoencoder", "LatentDMP", "corrupt", "group_matrix"]
