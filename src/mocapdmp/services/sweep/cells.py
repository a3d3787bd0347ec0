"""One cell of the ``sweep`` command: train on a fold's training trials, score its held-out trials.

This is the work a worker does (a process of the local engine, or a Ray
task): it gets the sweep's :class:`SweepData` once and a cell at a time,
and uses only the project's services (``train``, ``evaluate``,
``reconstruct``), so a cell scores exactly what those commands report.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core.errors import DataError
from ...core.motion import Motion
from .spec import Metric


@dataclass(frozen=True)
class Cell:
    """One setting, fold and seed. ``params``: the swept settings by dotted name (``{"dmp.basis": 20}``)."""

    params: dict[str, Any]
    fold: int
    seed: int


@dataclass(frozen=True)
class SweepData:
    """What every cell of a ``sweep`` needs, sent to each worker (or the Ray object store) once.

    Attributes
    ----------
    motions : tuple of Motion
    folds : tuple of tuple of str
        The held-out trials of each fold, by motion name.
    base : dict
        The fixed settings (``TrainConfig.to_json()``).
    metrics : tuple of Metric
    """

    motions: tuple[Motion, ...]
    folds: tuple[tuple[str, ...], ...]
    base: dict[str, Any]
    metrics: tuple[Metric, ...]


def cell_config(base: Mapping[str, Any], params: Mapping[str, Any], seed: int):  # type: ignore[no-untyped-def]
    """The training configuration of a cell: the fixed settings, the cell's swept ones, its seed."""
    from ...models import TrainConfig

    return TrainConfig.from_json(dict(base)).with_values(dict(params), what="--grid").replace(seed=int(seed))


def score(model: Any, motions: tuple[Motion, ...], metric: Metric) -> float:
    """A metric of ``model`` on held-out ``motions``: the mean of their mean per-channel RMSE (degrees)."""
    from ..models import evaluate

    if metric.kind == "rollout":
        return float(evaluate(model, motions).mean_rmse_deg)
    if metric.kind == "observe":
        return float(evaluate(model, motions, observe=metric.observe).mean_rmse_deg)
    from ..reconstruct import reconstruct

    errors = []
    for m in motions:
        kwargs = {} if metric.method is None else {"method": metric.method}
        result = reconstruct(model, m, missing=[metric.missing], **kwargs)
        if result.mean_rmse_deg is None:
            raise DataError(f"{metric.name}: {m.name} holds no angle of {metric.missing} to compare with")
        errors.append(result.mean_rmse_deg)
    return float(np.mean(errors))


def sweep_cell(data: SweepData, cell: Cell) -> dict[str, float]:
    """Train the cell's model on its fold's training trials and score every metric on the held-out ones."""
    from ..models import train

    held = set(data.folds[cell.fold])
    training = [m for m in data.motions if m.name not in held]
    unseen = tuple(m for m in data.motions if m.name in held)
    model = train(training, cell_config(data.base, cell.params, cell.seed))
    return {metric.name: score(model, unseen, metric) for metric in data.metrics}


__all__ = ["Cell", "SweepData", "cell_config", "score", "sweep_cell"]
