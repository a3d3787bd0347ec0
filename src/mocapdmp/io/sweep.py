"""Sweep files (``format = mocapdmp.sweep``): a table of cross-validated experiments, one row per cell.

A cell is one training and its scores: a setting of the swept keys, a
fold and a seed. Layout, schema version 1::

    /                   attrs: format, schema_version, created_by
    /protocol           JSON text: what every row was measured under (the data's
                        digest, the folds' held-out trials, the metrics, the fixed
                        settings); a later run adds to the file only under the same one
    /cells              the table, one entry per row in each array:
    /cells/params       str (n,): the swept settings of the row, a JSON object
    /cells/fold         int64 (n,)
    /cells/seed         int64 (n,)
    /cells/metric_names str (m,)
    /cells/metrics      float64 (n, m): NaN where a row has no value (a failed cell)
    /cells/seconds      float64 (n,): wall time of the cell (training and scoring)
    /cells/host         str (n,): the machine that ran it
    /cells/error        str (n,): one line, empty for a cell that worked
    /cells/attempts     int64 (n,): 2 for a cell retried after its worker was killed

Adding rows (:func:`add_rows`) holds the file's writers' lock
(:func:`mocapdmp.io.atomic.writer_lock`), reads the rows already there,
puts the new ones beside them (a row of the same cell replaces the old
one) and writes the whole table to a temporary file that is then renamed
over the old one, so that a killed or interrupted writer leaves the file
as it was and two writers never lose each other's rows.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..core.errors import FileFormatError, MocapDmpError, OutputExistsError
from ._text import quote
from .atomic import atomic_path, writer_lock
from .hdf5 import _text_attr, member, open_file, read_array, read_strings, read_text, write_array, write_header, write_strings, write_text

SWEEP_FORMAT = "mocapdmp.sweep"
SWEEP_SCHEMA = 1
_SUPPORTED = {SWEEP_FORMAT: SWEEP_SCHEMA}
_INT_COLUMNS = ("fold", "seed", "attempts")
_TEXT_COLUMNS = ("params", "host", "error")


def cell_key(params: Mapping[str, Any], fold: int, seed: int) -> str:
    """The identity of a cell: its settings (canonical JSON), fold and seed."""
    return json.dumps([dict(sorted(params.items())), int(fold), int(seed)], sort_keys=True, separators=(",", ":"))


@dataclass(frozen=True)
class SweepRow:
    """One cell of a sweep and what came of it.

    Attributes
    ----------
    params : dict of str to JSON value
        The swept settings (``{"dmp.basis": 20}``).
    fold, seed : int
    metrics : dict of str to float
        Each metric's value; empty for a cell that failed.
    seconds : float
        Wall time of the cell.
    host : str
        The machine that ran it.
    error : str
        One line; empty when the cell worked.
    attempts : int
        How many times it was started (2: retried once after its worker died).
    """

    params: dict[str, Any]
    fold: int
    seed: int
    metrics: dict[str, float] = field(default_factory=dict)
    seconds: float = 0.0
    host: str = ""
    error: str = ""
    attempts: int = 1

    @property
    def key(self) -> str:
        return cell_key(self.params, self.fold, self.seed)

    @property
    def ok(self) -> bool:
        return not self.error


@dataclass(frozen=True)
class SweepFile:
    """A sweep file's protocol (a JSON object) and its rows, in the order they were stored."""

    protocol: dict[str, Any]
    rows: tuple[SweepRow, ...]
    created_by: str = ""


def is_sweep_file(path: str | PathLike[str]) -> bool:
    """Whether ``path`` is an HDF5 file whose ``format`` is ``mocapdmp.sweep`` (False for anything unreadable).

    Only a regular file is opened: a FIFO or a device is not a sweep file,
    and opening one could block (whoever reads it next refuses it).
    """
    if not os.path.isfile(path):
        return False
    try:
        with h5py.File(path, "r") as f:
            value = f.attrs.get("format")
    except (OSError, ValueError):
        return False
    if isinstance(value, (bytes, np.bytes_)):
        value = bytes(value).decode("utf-8", "replace")
    return value == SWEEP_FORMAT


def read_sweep(path: str | PathLike[str]) -> SweepFile:
    """Read a sweep file: its protocol and every row (each array checked before it is read)."""
    p = Path(path)
    with open_file(p, [SWEEP_FORMAT], _SUPPORTED) as f:
        created_by = _text_attr(f, "created_by", p, required=False, default="") or ""
        protocol = _json(read_text(member(f, "protocol", p), p), p, "/protocol")  # type: ignore[arg-type]
        if not isinstance(protocol, dict):
            raise FileFormatError("/protocol should be a JSON object", path=p)
        g = member(f, "cells", p, kind=h5py.Group)
        assert isinstance(g, h5py.Group)
        n = member(g, "fold", p).shape[0]  # type: ignore[union-attr]
        ints = {k: read_array(member(g, k, p), p, kinds="iu", shape=(n,)) for k in _INT_COLUMNS}  # type: ignore[arg-type]
        texts = {k: read_strings(member(g, k, p), p, length=n) for k in _TEXT_COLUMNS}  # type: ignore[arg-type]
        names = read_strings(member(g, "metric_names", p), p)  # type: ignore[arg-type]
        metrics = read_array(member(g, "metrics", p), p, shape=(n, len(names)))  # type: ignore[arg-type]
        seconds = read_array(member(g, "seconds", p), p, shape=(n,), finite=True)  # type: ignore[arg-type]
    rows = []
    for i in range(n):
        params = _json(texts["params"][i], p, f"/cells/params[{i}]")
        if not isinstance(params, dict):
            raise FileFormatError(f"/cells/params[{i}] should be a JSON object", path=p)
        values = {name: float(metrics[i, j]) for j, name in enumerate(names) if not math.isnan(metrics[i, j])}
        rows.append(SweepRow(params=params, fold=int(ints["fold"][i]), seed=int(ints["seed"][i]), metrics=values,
                             seconds=float(seconds[i]), host=texts["host"][i], error=texts["error"][i],
                             attempts=int(ints["attempts"][i])))  # fmt: skip
    return SweepFile(protocol=protocol, rows=tuple(rows), created_by=created_by)


def _json(text: str, path: Path, where: str) -> Any:
    try:
        return json.loads(text)
    except ValueError as exc:
        raise FileFormatError(f"{where} is not valid JSON ({quote(str(exc), 80)[1:-1]})", path=path) from None


def _write(tmp: Path, protocol: Mapping[str, Any], rows: Sequence[SweepRow]) -> None:
    names = list(dict.fromkeys(name for r in rows for name in r.metrics))
    metrics = np.full((len(rows), len(names)), np.nan)
    for i, r in enumerate(rows):
        for j, name in enumerate(names):
            if name in r.metrics:
                metrics[i, j] = r.metrics[name]
    with h5py.File(tmp, "w") as f:
        write_header(f, SWEEP_FORMAT, SWEEP_SCHEMA)
        write_text(f, "protocol", json.dumps(dict(protocol), sort_keys=True, allow_nan=False))
        g = f.create_group("cells")
        write_strings(g, "params", [json.dumps(r.params, sort_keys=True, allow_nan=False) for r in rows])
        for k in _INT_COLUMNS:
            _column(g, k, np.array([getattr(r, k) for r in rows], dtype=np.int64))
        write_strings(g, "metric_names", names)
        _column(g, "metrics", metrics)
        _column(g, "seconds", np.array([r.seconds for r in rows], dtype=np.float64))
        write_strings(g, "host", [r.host for r in rows])
        write_strings(g, "error", [" ".join(r.error.split()) for r in rows])


def _column(g: h5py.Group, name: str, value: np.ndarray) -> None:
    # HDF5's checksum filter needs chunks, and chunks need a non-empty array
    if value.size:
        write_array(g, name, value)
    else:
        g.create_dataset(name, data=value)


def check_protocol(path: Path, stored: Mapping[str, Any], protocol: Mapping[str, Any], keys: Iterable[str]) -> None:
    """Refuse to add to a sweep measured under another protocol (``keys``: the parts that must agree)."""
    for k in keys:
        if stored.get(k) != protocol.get(k):
            raise OutputExistsError(
                f"holds a sweep of other {k.replace('_', ' ')} than this one: give another --out, or --force to start over",
                path=path,
            )


def add_rows(
    path: str | PathLike[str],
    protocol: Mapping[str, Any],
    rows: Sequence[SweepRow],
    *,
    same: Iterable[str] = (),
    replace: bool = False,
) -> SweepFile:
    """Add rows to the sweep file ``path`` (created if missing), atomically and under its writers' lock.

    Parameters
    ----------
    protocol
        Stored as the file's protocol.
    same
        Keys of ``protocol`` that must equal those of the protocol already
        stored (:func:`check_protocol`); a row of a cell already there
        replaces it.
    replace
        Start the file over: the rows already there are dropped (``--force``).

    Returns
    -------
    SweepFile
        What the file holds now.
    """
    p = Path(path)
    with writer_lock(p):
        old: tuple[SweepRow, ...] = ()
        if p.exists() and not replace:
            if not is_sweep_file(p):
                raise OutputExistsError("exists and is not a sweep file; pass --force to replace it", path=p)
            stored = read_sweep(p)
            check_protocol(p, stored.protocol, protocol, same)
            old = stored.rows
        merged: dict[str, SweepRow] = {r.key: r for r in old}
        for r in rows:
            merged[r.key] = r
        table = tuple(merged.values())
        # the rows are finished work: a Ctrl-C while they are written lets the write finish first
        with atomic_path(p, force=True, on_interrupt="finish") as tmp:
            _write(tmp, protocol, table)
    return SweepFile(protocol=dict(protocol), rows=table)


def existing_rows(path: str | PathLike[str], protocol: Mapping[str, Any], *, same: Iterable[str] = ()) -> tuple[SweepRow, ...]:
    """The rows of ``path`` that a run under ``protocol`` may reuse (none if the file does not exist).

    Raises
    ------
    OutputExistsError
        The file is not a sweep file, or its protocol differs in ``same``.
    """
    p = Path(path)
    if not p.exists():
        return ()
    if p.is_dir():
        raise MocapDmpError("is a folder, expected a file name", path=p)
    if not is_sweep_file(p):
        raise OutputExistsError("exists and is not a sweep file; pass --force to replace it", path=p)
    stored = read_sweep(p)
    check_protocol(p, stored.protocol, protocol, same)
    return stored.rows


__all__ = ["SWEEP_FORMAT", "SWEEP_SCHEMA", "SweepFile", "SweepRow", "add_rows", "cell_key", "check_protocol",
           "existing_rows", "is_sweep_file", "read_sweep"]  # fmt: skip
