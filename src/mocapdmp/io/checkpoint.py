"""Checkpoint files (``format = mocapdmp.checkpoint``): the HDF5 layout of a trained model.

Layout, schema version 1::

    /                       attrs: format, schema_version, created_by, kind, fps
    /config                 JSON text of the training configuration
    /skeleton               as in dataset files (original ASF + table)
    /channels               str (n_channels,): the modelled channels
    /fill_channels          str: the other channels of the skeleton
    /params/<name>          one dataset per learned array (network weights, ...)
    /movements/<label>      attrs: the movement's scalars; datasets: its arrays
    /normaliser/<name>      mean, std of the modelled channels (if any)
    /history/<name>         float64 (n_steps,): loss components per step
    /motions/<name>         optional motions, as in dataset files

Loading reads data only: arrays and JSON. Nothing is unpickled, no
``torch.load``.
"""

from __future__ import annotations

import json
from os import PathLike
from pathlib import Path

import h5py
import numpy as np

from ..core.checkpoint import Checkpoint, MovementState
from ..core.dataset import check_motion_name
from ..core.errors import FileFormatError
from ..core.motion import Motion
from .atomic import atomic_path
from .hdf5 import MOTION_FILE_FORMATS, _read_strings, _STR, open_file, read_skeleton, write_header, write_motion, write_skeleton

CHECKPOINT_FORMAT = "mocapdmp.checkpoint"
CHECKPOINT_SCHEMA = 1
MOTION_FILE_FORMATS[CHECKPOINT_FORMAT] = CHECKPOINT_SCHEMA  # checkpoints may carry motions too


def _write_arrays(g: h5py.Group, arrays: dict[str, np.ndarray]) -> None:
    for name, value in arrays.items():
        check_motion_name(name)
        g.create_dataset(name, data=np.asarray(value))


def _read_arrays(g: h5py.Group | None) -> dict[str, np.ndarray]:
    if g is None:
        return {}
    return {name: np.asarray(g[name][()]) for name in g}


def _attr(value: object) -> object:
    if isinstance(value, (bytes, np.bytes_)):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value


def write_checkpoint(
    path: str | PathLike[str],
    checkpoint: Checkpoint,
    *,
    force: bool = False,
    motions: tuple[Motion, ...] = (),
) -> Path:
    """Write a checkpoint atomically; refuse to replace a file without ``force``."""
    p = Path(path)
    with atomic_path(p, force=force) as tmp:
        with h5py.File(tmp, "w", track_order=True) as f:
            write_header(f, CHECKPOINT_FORMAT, CHECKPOINT_SCHEMA)
            f.attrs["kind"] = checkpoint.kind
            f.attrs["fps"] = float(checkpoint.fps)
            f.create_dataset("config", data=json.dumps(checkpoint.config, sort_keys=True), dtype=_STR)
            write_skeleton(f, checkpoint.skeleton)
            f.create_dataset("channels", data=np.array(checkpoint.channels, dtype=object), dtype=_STR)
            f.create_dataset("fill_channels", data=np.array(checkpoint.fill_channels, dtype=object), dtype=_STR)
            _write_arrays(f.create_group("params", track_order=True), checkpoint.params)
            moves = f.create_group("movements", track_order=True)
            for m in checkpoint.movements:
                check_motion_name(m.label)
                g = moves.create_group(m.label, track_order=True)
                _write_arrays(g, m.arrays)
                for k, v in m.attrs.items():
                    g.attrs[k] = v
            _write_arrays(f.create_group("normaliser"), checkpoint.normaliser)
            _write_arrays(f.create_group("history", track_order=True), checkpoint.history)
            for motion in motions:
                write_motion(f, motion)
    return p


def read_checkpoint(path: str | PathLike[str]) -> Checkpoint:
    """Read a checkpoint file; errors for foreign, damaged or newer files."""
    p = Path(path)
    with open_file(p, [CHECKPOINT_FORMAT], {CHECKPOINT_FORMAT: CHECKPOINT_SCHEMA}) as f:
        try:
            config = json.loads(f["config"][()].decode() if isinstance(f["config"][()], bytes) else f["config"][()])
            movements = tuple(
                MovementState(
                    label=label,
                    arrays=_read_arrays(f["movements"][label]),
                    attrs={k: _attr(v) for k, v in f["movements"][label].attrs.items()},
                )
                for label in f["movements"]
            )
            return Checkpoint(
                kind=str(_attr(f.attrs["kind"])),
                config=config,
                skeleton=read_skeleton(f, p),
                channels=_read_strings(f["channels"]),
                fill_channels=_read_strings(f["fill_channels"]),
                fps=float(f.attrs["fps"]),
                params=_read_arrays(f.get("params")),
                movements=movements,
                normaliser=_read_arrays(f.get("normaliser")),
                history=_read_arrays(f.get("history")),
            )
        except (KeyError, ValueError, json.JSONDecodeError) as exc:
            raise FileFormatError(f"damaged checkpoint ({exc})", path=p) from None
