"""Showing a sweep file: ``info SWEEP.h5`` and the end of ``sweep`` (no torch, no ray: only the file is read)."""

from __future__ import annotations

import math
from typing import Any

from ._common import out, print_json


def _number(x: float | None) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.3f}"


def _params(params: dict[str, Any]) -> str:
    from ..services.sweep.report import value_text

    return " ".join(f"{k}={value_text(v)}" for k, v in params.items()) or "(fixed settings)"


def show_best(summary: Any) -> None:
    """One line per metric: the best setting, its validation and report means, and how it was chosen."""
    for c in summary.best:
        if c.params is None:
            out.print(f"best for {c.metric}: none yet ({c.note})", markup=False)
            continue
        report = f", {_number(c.report_mean)} on the report folds" if c.report_folds else ""
        out.print(f"best for {c.metric}: {_params(c.params)}: {_number(c.validation_mean)} on the validation folds"
                  f"{report} ({c.note})", markup=False)  # fmt: skip


def show_sweep(summary: Any, *, json_out: bool = False, cells: bool = True) -> None:
    """The table of a sweep file (one row per cell, or per setting with ``cells`` False) and the best settings."""
    if json_out:
        print_json(summary.to_json())
        return
    from rich.table import Table

    p = summary.table.protocol
    folds = p.get("folds", {})
    out.print(
        f"{summary.path}: mocapdmp.sweep ({summary.table.created_by}), {len(summary.rows)} cells of "
        f"{p.get('data_file', 'a dataset')} ({len(p.get('trials', []))} trials), folds {folds.get('spec', '?')} "
        f"({summary.n_folds}), seeds {','.join(map(str, p.get('seeds', [])))}",
        markup=False,
    )
    if cells:
        table = Table("setting", "fold", "seed", *summary.metrics, "seconds", "host", "error")
        for r in summary.rows:
            table.add_row(_params(r.params), str(r.fold), str(r.seed), *(_number(r.metrics.get(m)) for m in summary.metrics),
                          f"{r.seconds:.1f}", r.host, (r.error or "") + (" (retried)" if r.attempts > 1 else ""))  # fmt: skip
    else:
        import numpy as np

        table = Table("setting", "cells", *(f"{m} (mean ± sd over folds)" for m in summary.metrics), "failed")
        groups: dict[str, list[Any]] = {}
        for r in summary.rows:
            groups.setdefault(_params(r.params), []).append(r)
        for name, rows in groups.items():
            stats = []
            for m in summary.metrics:
                by_fold: dict[int, list[float]] = {}
                for r in rows:
                    if m in r.metrics:
                        by_fold.setdefault(r.fold, []).append(r.metrics[m])
                means = [float(np.mean(v)) for v in by_fold.values()]
                stats.append(f"{np.mean(means):.3f} ± {np.std(means):.3f}" if means else "-")
            table.add_row(name, str(len(rows)), *stats, str(sum(not r.ok for r in rows)))
    out.print(table)
    show_best(summary)


def show_sweep_file(path: Any, *, json_out: bool = False) -> None:
    """``info SWEEP.h5``."""
    from ..services.sweep.report import sweep_info

    show_sweep(sweep_info(path), json_out=json_out)
