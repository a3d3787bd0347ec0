"""Sweeps: cross-validated experiments, on this machine or on a Ray cluster (``mocapdmp sweep``).

A sweep trains one model per *cell* (a setting of the swept training
keys, a fold, a seed) on the fold's training trials and scores it on the
fold's held-out trials with the project's own evaluation. The cells run on
an engine (:mod:`.engines`: worker processes here, or Ray tasks), their
results go to a sweep file as they finish (:mod:`mocapdmp.io.sweep`), a
rerun reuses the finished ones, and the best setting is chosen on the
validation folds only (:mod:`.report`).

Importing this package (and reading a sweep file) imports neither torch
nor ray: the engines load them where cells run.
"""

from ...io.sweep import SweepFile, SweepRow, read_sweep
from .cells import Cell, SweepData, sweep_cell
from .engines import ENGINES, default_threads
from .report import Choice, SweepSummary, choose, plot_sweep_to_file, summarise, sweep_info
from .run import PROTOCOL_KEYS, CellsResult, SweepEvent, SweepPlan, SweepResult, plan_sweep, run_cells, sweep
from .spec import Metric, make_folds, parse_grid, parse_metric, parse_seeds

__all__ = [
    "ENGINES", "PROTOCOL_KEYS", "Cell", "CellsResult", "Choice", "Metric", "SweepData", "SweepEvent", "SweepFile",
    "SweepPlan", "SweepResult", "SweepRow", "SweepSummary", "choose", "default_threads", "make_folds", "parse_grid",
    "parse_metric", "parse_seeds", "plan_sweep", "plot_sweep_to_file", "read_sweep", "run_cells", "summarise", "sweep",
    "sweep_cell", "sweep_info",
]  # fmt: skip
