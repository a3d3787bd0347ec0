"""Running a sweep: the cells still to do on an engine, each result added to the sweep file as it arrives.

:func:`run_cells` is the general form (any work function over any cells:
the benchmarks run their folds and experiments through it);
:func:`sweep` is the ``sweep`` command's: the cells of a grid of training
settings, folds and seeds over one dataset file, scored by
:func:`mocapdmp.services.sweep.cells.sweep_cell`.

Resuming: a cell already in the sweep file (same settings, fold and seed,
under the same protocol) is reused, unless it failed, in which case it
runs again. Each finished cell is in the file before the next one is
awaited, so Ctrl-C, or a killed sweep, keeps every cell that finished.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any

from ...core.errors import ConfigError
from ...io.sweep import SweepRow, add_rows, cell_key, existing_rows
from .cells import Cell, SweepData, sweep_cell
from .engines import make_engine
from .spec import (
    base_config,
    data_digest,
    identity,
    make_folds,
    parse_grid,
    parse_metrics,
    parse_seeds,
    parse_validation,
    settings,
)

PROTOCOL_KEYS = ("data", "folds", "metrics", "fixed_settings")
"""The parts of a ``sweep`` protocol a rerun must share to reuse the cells of a sweep file."""


@dataclass(frozen=True)
class SweepEvent:
    """Progress of a sweep, sent once at the start (``row`` None) and once per cell that finishes.

    Attributes
    ----------
    done, total : int
        Cells finished (reused ones included) and in all.
    reused : int
        Cells taken from the sweep file.
    failed : int
        Cells that finished with an error in this run.
    row : SweepRow or None
        The cell that just finished.
    engine : str
        How the cells run, in words.
    """

    done: int
    total: int
    reused: int
    failed: int
    row: SweepRow | None = None
    engine: str = ""


SweepProgress = Callable[[SweepEvent], None]


@dataclass(frozen=True)
class CellsResult:
    """What :func:`run_cells` did: every planned cell's row (in the plan's order) and where they were written."""

    rows: tuple[SweepRow, ...]
    path: Path | None
    reused: int
    ran: int
    failed: int
    seconds: float
    engine: str


def run_cells(
    cells: Sequence[Cell],
    work: Callable[[Any, Any], Mapping[str, float]],
    shared: Any,
    *,
    engine: str = "local",
    workers: int = 1,
    address: str | None = None,
    threads: int | None = None,
    out: str | PathLike[str] | None = None,
    protocol: Mapping[str, Any] | None = None,
    same: Sequence[str] = (),
    force: bool = False,
    progress: SweepProgress | None = None,
) -> CellsResult:
    """Run ``work(shared, cell)`` for every cell not finished already, on an engine.

    Parameters
    ----------
    cells
        The plan. ``work`` gets each :class:`Cell` and returns its metrics
        (names to numbers); it must be importable by name (a module-level
        function) so that worker processes can load it.
    shared
        What every cell reads (the data): sent to each worker once.
    engine, workers, address, threads
        See :mod:`mocapdmp.services.sweep.engines`.
    out
        The sweep file: cells it holds (and that worked) are reused, each
        new one is added as it finishes. None: nothing is read or written.
    protocol
        Stored in ``out``; ``same`` names its parts that a file must share for its cells to be reused.
    force
        Start ``out`` over instead of reusing it (the old file stays until the first cell finishes).
    """
    t0 = time.perf_counter()
    runner = make_engine(engine, workers=workers, address=address, threads=threads)
    protocol = dict(protocol or {})
    path = None if out is None else Path(out)
    keys = [cell_key(c.params, c.fold, c.seed) for c in cells]
    if len(set(keys)) != len(keys):
        raise ConfigError("the sweep plans a cell twice")
    known: dict[str, SweepRow] = {}
    if path is not None and not force:
        known = {r.key: r for r in existing_rows(path, protocol, same=same) if r.ok}
    rows: dict[str, SweepRow] = {k: known[k] for k in keys if k in known}
    todo = [i for i, k in enumerate(keys) if k not in rows]
    reused, failed = len(rows), 0
    describe = runner.describe()
    if progress is not None:
        progress(SweepEvent(done=reused, total=len(cells), reused=reused, failed=0, engine=describe))
    fresh = force
    for outcome in runner.run(work, shared, [cells[i] for i in todo]):
        cell = cells[todo[outcome.index]]
        row = SweepRow(params=dict(cell.params), fold=cell.fold, seed=cell.seed, metrics=outcome.metrics,
                       seconds=outcome.seconds, host=outcome.host, error=outcome.error, attempts=outcome.attempts)  # fmt: skip
        if path is not None:
            add_rows(path, protocol, [row], same=same, replace=fresh)
            fresh = False
        rows[row.key] = row
        failed += not row.ok
        if progress is not None:
            progress(SweepEvent(done=len(rows), total=len(cells), reused=reused, failed=failed, row=row, engine=describe))
    return CellsResult(rows=tuple(rows[k] for k in keys), path=path, reused=reused, ran=len(todo), failed=failed,
                       seconds=time.perf_counter() - t0, engine=describe)  # fmt: skip


@dataclass(frozen=True)
class SweepPlan:
    """The cells of a ``sweep``, the data they share and the protocol stored with their rows."""

    cells: tuple[Cell, ...]
    data: SweepData
    protocol: dict[str, Any]


def plan_sweep(
    data: str | PathLike[str],
    *,
    folds: str | int,
    grid: Sequence[str] = (),
    metrics: Sequence[str] = (),
    seeds: str | Sequence[int] | None = None,
    overrides: Sequence[str] = (),
    validate: str | None = None,
) -> SweepPlan:
    """The cells of a sweep over the motions of a dataset file (see :func:`sweep` for the parameters)."""
    from ..inputs import load_motions

    motions = tuple(load_motions([data]))
    fold_sets = make_folds(motions, folds)
    swept = parse_grid(grid)
    measured = parse_metrics(metrics)
    seed_list = parse_seeds(seeds)
    base = base_config(overrides)
    from ..models import max_steps

    cap = max_steps()
    if cap is not None and base.steps > cap:  # the cells carry the bound: a cluster's workers need not share this environment
        base = base.replace(steps=cap)
    clash = sorted(set(swept) & {s.split("=", 1)[0].strip() for s in overrides})
    if clash:
        raise ConfigError(f"{clash[0]} is both swept (--grid) and fixed (--set)")
    from .cells import cell_config

    for setting in settings(swept):  # every combination is a valid configuration before anything runs
        cell_config(base.to_json(), setting, 0)
    cells = tuple(Cell(params=s, fold=f, seed=seed) for s in settings(swept) for seed in seed_list for f in range(len(fold_sets)))
    protocol = {
        "kind": "sweep",
        "data": data_digest(motions),
        "data_file": Path(data).name,
        "trials": [m.name for m in motions],
        "folds": {"spec": str(folds), "held_out": [list(f) for f in fold_sets]},
        "metrics": [m.name for m in measured],
        "fixed_settings": identity(base),
        "grid": {k: list(v) for k, v in swept.items()},
        "seeds": list(seed_list),
        "validation": list(parse_validation(validate, len(fold_sets))),
    }
    return SweepPlan(cells=cells, data=SweepData(motions=motions, folds=fold_sets, base=base.to_json(), metrics=measured),
                     protocol=protocol)  # fmt: skip


@dataclass(frozen=True)
class SweepResult:
    """A finished (or interrupted-free) sweep: this run's cells and the whole file afterwards."""

    path: Path
    plan: SweepPlan
    cells: CellsResult


def sweep(
    data: str | PathLike[str],
    out: str | PathLike[str],
    *,
    folds: str | int,
    grid: Sequence[str] = (),
    metrics: Sequence[str] = (),
    seeds: str | Sequence[int] | None = None,
    overrides: Sequence[str] = (),
    validate: str | None = None,
    engine: str = "local",
    workers: int = 1,
    address: str | None = None,
    threads: int | None = None,
    force: bool = False,
    progress: SweepProgress | None = None,
) -> SweepResult:
    """Cross-validate training settings on a dataset file: every setting of the grid, fold and seed is a cell.

    Parameters
    ----------
    data
        A dataset file (``DATA.h5``); every motion in it is a trial.
    out
        The sweep file (``SWEEP.h5``): created, or added to (its finished cells reused).
    folds
        ``K``, ``loo`` or ``by-style`` (:func:`mocapdmp.services.sweep.spec.make_folds`).
    grid
        ``KEY=V1,V2,...`` items, the keys of ``train --set``.
    metrics
        ``rollout`` (default), ``observe:K``, ``reconstruct:GROUP[:METHOD]``.
    seeds
        ``0,1,2``; default 0.
    overrides
        ``KEY=VALUE``: settings fixed for every cell (as ``train --set``).
    validate
        The folds the best setting is chosen on (default: the first half).
    engine, workers, address
        ``local`` with ``workers`` processes, or ``ray`` (a local cluster of
        ``workers`` CPUs, or the cluster at ``address``).
    threads
        ``local``: CPU threads per worker (default: its share of the cores).
    force
        Start ``out`` over.
    progress
        Called with a :class:`SweepEvent` at the start and as each cell finishes.
    """
    plan = plan_sweep(data, folds=folds, grid=grid, metrics=metrics, seeds=seeds, overrides=overrides, validate=validate)
    result = run_cells(plan.cells, sweep_cell, plan.data, engine=engine, workers=workers, address=address,
                       threads=threads, out=out, protocol=plan.protocol, same=PROTOCOL_KEYS, force=force,
                       progress=progress)  # fmt: skip
    return SweepResult(path=Path(out), plan=plan, cells=result)


__all__ = ["PROTOCOL_KEYS", "CellsResult", "SweepEvent", "SweepPlan", "SweepProgress", "SweepResult", "plan_sweep",
           "run_cells", "sweep"]  # fmt: skip
