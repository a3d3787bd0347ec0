"""Torch modules for the neural models (filled by the AE-DMP work)."""
