"""Exporting a motion to other tools' formats (BVH): no model, no torch."""

from __future__ import annotations

from dataclasses import dataclass
from os import PathLike
from pathlib import Path

import numpy as np

from ..core.errors import ConfigError
from ..core.motion import Motion


@dataclass(frozen=True)
class BVHResult:
    """What :func:`export_bvh` wrote."""

    path: Path
    frames: int
    fps: float
    scale: float


def export_bvh(
    motion: Motion, out: str | PathLike[str], *, scale: float | str = 1.0, force: bool = False
) -> BVHResult:
    """Write a complete motion as BVH; ``scale`` a factor on lengths, or ``metres``.

    A motion on a BVH skeleton is written on that skeleton (its own header:
    hierarchy, joint names, offsets, channel layout); one on an ASF skeleton
    is converted. ``metres`` scales by the skeleton's metres per length unit.
    """
    from ..io.bvh import write_bvh

    if isinstance(scale, str):
        if scale not in ("metres", "meters"):
            try:
                scale = float(scale)
            except ValueError:
                raise ConfigError(f"--scale: expected a number or 'metres', got {scale[:80]!r}") from None
        else:
            scale = motion.skeleton.metres_per_unit
    if not np.isfinite(scale) or scale <= 0:
        raise ConfigError(f"--scale must be a positive number, got {scale}")
    path = write_bvh(motion, out, scale=float(scale), force=force)
    return BVHResult(path=path, frames=motion.n_frames, fps=motion.fps, scale=float(scale))
