"""What a sweep file says: its cells as JSON, the best setting per metric, and its figure.

The best setting is chosen on the *validation* folds only (the protocol's
``validation``, by default the first half of the folds): the setting with
the lowest mean over those folds' cells (every seed) among the settings
whose validation cells all worked. Its mean over the other folds, the
*report* folds, whose held-out trials played no part in the choice, is
the figure to quote; the mean over the validation folds is optimistic (it
is the minimum of several noisy means).

Reading a sweep file imports neither torch nor ray (``info SWEEP.h5``).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from ...core.errors import ConfigError, DataError
from ...io.sweep import SweepFile, SweepRow, read_sweep


def _setting_key(params: Mapping[str, Any]) -> str:
    return json.dumps(dict(sorted(params.items())), sort_keys=True)


def ordered(rows: Sequence[SweepRow], grid: Mapping[str, Sequence[Any]]) -> list[SweepRow]:
    """Rows by setting (in the grid's order; settings not in the grid last), then seed, then fold."""
    def place(r: SweepRow) -> tuple:  # type: ignore[type-arg]
        where = []
        for key, values in grid.items():
            value = r.params.get(key)
            where.append(list(values).index(value) if value in list(values) else len(values))
        return (tuple(where), _setting_key(r.params), r.seed, r.fold)

    return sorted(rows, key=place)


def cell_json(row: SweepRow, metrics: Sequence[str]) -> dict[str, Any]:
    """One cell as JSON: ``metric`` is its number with one metric, a mapping of name to number with several."""
    values = {m: row.metrics.get(m) for m in metrics}
    metric: Any = values[metrics[0]] if len(metrics) == 1 else values
    return {"params": row.params, "fold": row.fold, "seed": row.seed, "metric": metric, "seconds": row.seconds,
            "host": row.host, "error": row.error or None, "attempts": row.attempts}  # fmt: skip


@dataclass(frozen=True)
class Choice:
    """The best setting for one metric, chosen on the validation folds only.

    Attributes
    ----------
    metric : str
    params : dict or None
        None when no setting has every validation cell.
    validation_folds, report_folds : tuple of int
    validation_mean : float or None
        Its mean over the validation folds (what chose it: optimistic).
    report_mean : float or None
        Its mean over the report folds (None: every fold validates).
    candidates : int
        Settings with every validation cell; ``incomplete`` those without.
    """

    metric: str
    params: dict[str, Any] | None
    validation_folds: tuple[int, ...]
    report_folds: tuple[int, ...]
    validation_mean: float | None
    report_mean: float | None
    candidates: int
    incomplete: int

    @property
    def note(self) -> str:
        v = ",".join(map(str, self.validation_folds))
        if self.params is None:
            return f"no setting has every cell of the validation folds {v} yet"
        if not self.report_folds:
            return f"chosen on folds {v}, which are every fold: no fold is left to report it (give --validate fewer folds)"
        rep = ",".join(map(str, self.report_folds))
        return (f"chosen on the validation folds {v} only; the report folds {rep} (whose trials played no part in the "
                "choice) give its figure")  # fmt: skip

    def to_json(self) -> dict[str, Any]:
        return {"metric": self.metric, "params": self.params, "validation_folds": list(self.validation_folds),
                "report_folds": list(self.report_folds), "validation_mean": self.validation_mean,
                "report_mean": self.report_mean, "candidates": self.candidates, "incomplete": self.incomplete,
                "note": self.note}  # fmt: skip


def choose(rows: Sequence[SweepRow], metric: str, validation: Sequence[int], n_folds: int, seeds: Sequence[int]) -> Choice:
    """The best setting for ``metric`` (see the module docstring)."""
    val = tuple(sorted(set(validation)))
    report = tuple(f for f in range(n_folds) if f not in val)
    by_setting: dict[str, list[SweepRow]] = {}
    params: dict[str, dict[str, Any]] = {}
    for r in rows:
        k = _setting_key(r.params)
        by_setting.setdefault(k, []).append(r)
        params[k] = r.params
    best: tuple[float, str] | None = None
    incomplete = 0
    for k, group in by_setting.items():
        got = {(r.fold, r.seed): r.metrics.get(metric) for r in group if r.ok}
        needed = [(f, s) for f in val for s in seeds]
        if any(got.get(c) is None for c in needed):
            incomplete += 1
            continue
        mean = float(np.mean([got[c] for c in needed]))
        if best is None or mean < best[0]:
            best = (mean, k)
    if best is None:
        return Choice(metric, None, val, report, None, None, 0, incomplete)
    group = by_setting[best[1]]
    rep = [r.metrics[metric] for r in group if r.ok and r.fold in report and metric in r.metrics]
    return Choice(metric, params[best[1]], val, report, best[0], float(np.mean(rep)) if rep else None,
                  len(by_setting) - incomplete, incomplete)  # fmt: skip


@dataclass(frozen=True)
class SweepSummary:
    """A sweep file read for showing: its rows in order, its metrics, and the best setting of each metric."""

    path: Path
    table: SweepFile
    rows: tuple[SweepRow, ...]
    metrics: tuple[str, ...]
    grid: dict[str, list[Any]]
    n_folds: int
    best: tuple[Choice, ...]

    def to_json(self) -> dict[str, Any]:
        return {"cells": [cell_json(r, self.metrics) for r in self.rows], "best": {c.metric: c.to_json() for c in self.best}}


def summarise(table: SweepFile, path: Path) -> SweepSummary:
    """A sweep file's rows ordered, with the best setting of each metric (see :func:`choose`)."""
    p = table.protocol
    metrics = tuple(p.get("metrics") or dict.fromkeys(m for r in table.rows for m in r.metrics))
    grid = dict(p.get("grid") or {})
    folds = p.get("folds", {}).get("held_out")
    n_folds = len(folds) if isinstance(folds, list) else 1 + max((r.fold for r in table.rows), default=0)
    seeds = p.get("seeds") or sorted({r.seed for r in table.rows})
    validation = p.get("validation") or list(range((n_folds + 1) // 2))
    rows = tuple(ordered(table.rows, grid))
    best = tuple(choose(rows, m, validation, n_folds, seeds) for m in metrics)
    return SweepSummary(path=path, table=table, rows=rows, metrics=metrics, grid=grid, n_folds=n_folds, best=best)


def sweep_info(path: str | PathLike[str]) -> SweepSummary:
    """Read a sweep file for ``info`` and ``--json`` (no torch, no ray)."""
    p = Path(path)
    return summarise(read_sweep(p), p)


# --- the figure ------------------------------------------------------------------------


def value_text(value: Any) -> str:
    if isinstance(value, list):
        return ",".join(map(str, value))
    return "none" if value is None else str(value)


def _others(params: Mapping[str, Any], key: str) -> str:
    """The label of a curve: the settings of ``params`` other than ``key``."""
    return ", ".join(f"{k}={value_text(v)}" for k, v in sorted(params.items()) if k != key)


@dataclass(frozen=True)
class Curve:
    """One line of the sweep figure: a metric against one swept key, the other keys held at ``others``.

    ``mean`` and ``spread`` (the standard deviation over folds of the per-fold means over seeds), one per value;
    NaN where no cell of that value worked.
    """

    metric: str
    key: str
    values: tuple[str, ...]
    others: str
    mean: np.ndarray
    spread: np.ndarray
    folds: np.ndarray


def curves(summary: SweepSummary) -> list[Curve]:
    """Every metric against every swept key, one curve per combination of the other keys."""
    keys = list(summary.grid) or ["(no swept setting)"]
    out = []
    for metric in summary.metrics:
        for key in keys:
            values = [value_text(v) for v in summary.grid.get(key, [None])]
            groups: dict[str, dict[str, dict[int, list[float]]]] = {}
            for r in summary.rows:
                if not r.ok or metric not in r.metrics:
                    continue
                others = _others(r.params, key)
                x = value_text(r.params.get(key)) if key in summary.grid else value_text(None)
                groups.setdefault(others, {}).setdefault(x, {}).setdefault(r.fold, []).append(r.metrics[metric])
            for others, by_value in groups.items():
                mean, spread, n = [], [], []
                for v in values:
                    per_fold = [float(np.mean(s)) for s in by_value.get(v, {}).values()]
                    mean.append(float(np.mean(per_fold)) if per_fold else np.nan)
                    spread.append(float(np.std(per_fold)) if per_fold else np.nan)
                    n.append(len(per_fold))
                out.append(Curve(metric, key, tuple(values), others, np.array(mean), np.array(spread), np.array(n)))
    return out


FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def plot_sweep_to_file(path: str | PathLike[str], out: str | PathLike[str], *, force: bool = False) -> Path:
    """Draw a sweep file (``plot sweep SWEEP.h5``): each metric against each swept key, spread over folds."""
    from ...io.atomic import atomic_path
    from ...plots import new_figure
    from ...plots.sweep import plot_sweep

    target = Path(out)
    if target.suffix.lower() not in FIGURE_SUFFIXES:
        raise ConfigError(f"--out {target}: expected a file ending in {', '.join(FIGURE_SUFFIXES)}")
    summary = sweep_info(path)
    if not summary.rows:
        raise DataError("holds no cell to draw", path=path)
    found = curves(summary)
    if not found:
        raise DataError("holds no cell that worked: nothing to draw", path=path)
    keys = list(summary.grid) or ["(no swept setting)"]
    fig = new_figure(4.2 * len(keys) + 0.8, 3.2 * len(summary.metrics) + 0.8)
    axes = fig.subplots(len(summary.metrics), len(keys), squeeze=False)
    best = {c.metric: c for c in summary.best}
    for i, metric in enumerate(summary.metrics):
        for j, key in enumerate(keys):
            chosen = best[metric].params
            mark = None
            if chosen is not None and key in chosen:
                mark = (_others(chosen, key), value_text(chosen[key]))
            mine = [c for c in found if c.metric == metric and c.key == key]
            values = mine[0].values if mine else tuple(value_text(v) for v in summary.grid.get(key, [None]))
            plot_sweep(axes[i, j], values, {c.others: (c.mean, c.spread) for c in mine}, key=key, metric=metric,
                       best=mark)  # fmt: skip
    first = summary.best[0]
    chosen = f"chosen on the validation folds {','.join(map(str, first.validation_folds))} only"
    fig.suptitle(f"{Path(path).name}: mean over the folds, bars their standard deviation; star: the best setting, {chosen}",
                 fontsize=8, wrap=True)  # fmt: skip
    with atomic_path(target, force=force, keep_suffix=True) as tmp:
        fig.savefig(tmp, dpi=120, format=target.suffix[1:].lower())
    return target


__all__ = ["Choice", "Curve", "SweepSummary", "cell_json", "choose", "curves", "ordered", "plot_sweep_to_file",
           "summarise", "sweep_info", "value_text"]  # fmt: skip


def sweep_file_summary(path: str | PathLike[str]) -> SweepSummary:
    """:func:`summarise` of the sweep file at ``path``."""
    return summarise(read_sweep(path), path)
