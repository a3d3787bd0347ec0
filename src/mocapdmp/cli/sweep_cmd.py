"""``mocapdmp sweep``: cross-validated experiments over training settings, here or on a Ray cluster."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from ._common import command, err, fail, out
from .commands import app

EXPERIMENT = "Experiment"
ENGINE = "Where the cells run"
OUTPUT = "Output"


class SweepBar:
    """A rich progress bar counting finished cells, fed by the sweep's progress events."""

    def __init__(self, enabled: bool = True) -> None:
        self.enabled = enabled
        self.progress = None
        self.task = None

    def __enter__(self) -> SweepBar:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.progress is not None:
            self.progress.__exit__(*exc)  # type: ignore[arg-type]

    def __call__(self, event) -> None:  # type: ignore[no-untyped-def]
        if not self.enabled:
            return
        if self.progress is None:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

            err.print(f"sweep: {event.total} cells, {event.reused} already in the file; {event.engine}", markup=False)
            self.progress = Progress(
                TextColumn("sweep"), BarColumn(), MofNCompleteColumn(), TextColumn("cells"), TimeElapsedColumn(),
                TimeRemainingColumn(), TextColumn("{task.fields[note]}"), console=err, transient=False,
            )  # fmt: skip
            self.progress.__enter__()
            self.task = self.progress.add_task("sweep", total=event.total, completed=event.done, note="")
        note = f"{event.failed} failed" if event.failed else ""
        if event.row is not None and event.row.error:
            err.print(f"cell {event.row.params} fold {event.row.fold} seed {event.row.seed} failed: {event.row.error}",
                      style="yellow", markup=False)  # fmt: skip
        self.progress.update(self.task, completed=event.done, note=note)


@app.command("sweep")
@command
def sweep_cmd(
    data: Annotated[Path, typer.Argument(help="A dataset file (DATA.h5): every motion in it is a trial.", metavar="DATA.h5")],
    out_path: Annotated[
        Path, typer.Option("--out", help="Sweep file to write; rerunning into it reuses its finished cells.",
                           metavar="FILE", rich_help_panel=OUTPUT)
    ],
    folds: Annotated[
        str, typer.Option("--folds", help="K (stratified by label: the i-th trial of each label is held out in fold "
                          "i mod K), loo (one trial per fold) or by-style (one fold per style of LABEL_STYLE_NNN names).",
                          metavar="K|loo|by-style", rich_help_panel=EXPERIMENT)
    ],
    grid: Annotated[
        Optional[list[str]], typer.Option("--grid", help="A swept setting, a key of train --set: KEY=V1,V2,... (repeat "
                                          "for a grid; ';' between values that hold commas).", metavar="KEY=V1,V2",
                                          rich_help_panel=EXPERIMENT)
    ] = None,
    metric: Annotated[
        Optional[list[str]], typer.Option("--metric", help="rollout (default), observe:K (the first K frames given) or "
                                          "reconstruct:GROUP[:METHOD] (GROUP missing); repeat for several. Each is the "
                                          "held-out trials' mean per-channel RMSE, degrees.",
                                          metavar="rollout|observe:K|reconstruct:GROUP", rich_help_panel=EXPERIMENT)
    ] = None,
    seeds: Annotated[
        Optional[str], typer.Option("--seeds", help="Training seeds, e.g. 0,1,2 or 0-4 (default 0).", metavar="S,S,...",
                                    rich_help_panel=EXPERIMENT)
    ] = None,
    overrides: Annotated[
        Optional[list[str]], typer.Option("--set", help="A setting fixed for every cell: SECTION.KEY=VALUE (repeat).",
                                          metavar="KEY=VALUE", rich_help_panel=EXPERIMENT)
    ] = None,
    validate: Annotated[
        Optional[str], typer.Option("--validate", help="Folds the best setting is chosen on (default: the first half); "
                                    "the others report it.", metavar="F,F,...", rich_help_panel=EXPERIMENT)
    ] = None,
    workers: Annotated[
        int, typer.Option("--workers", min=0, help="Cells at a time: worker processes (local; 0: in this process) or "
                          "the CPUs of the Ray cluster started here.", metavar="N", rich_help_panel=ENGINE)
    ] = 1,
    engine: Annotated[
        str, typer.Option("--engine", help="local (processes on this machine) or ray (pip install 'mocapdmp[ray]').",
                          metavar="local|ray", rich_help_panel=ENGINE)
    ] = "local",
    address: Annotated[
        Optional[str], typer.Option("--address", help="Join this Ray cluster (auto, or HOST:PORT) instead of starting one.",
                                    metavar="ADDR", rich_help_panel=ENGINE)
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the cells as one JSON object.", rich_help_panel=OUTPUT)] = False,
    force: Annotated[bool, typer.Option("--force", help="Start the sweep file over instead of reusing its cells.",
                                        rich_help_panel=OUTPUT)] = False,  # fmt: skip
) -> None:
    """Cross-validate training settings: one model per setting, fold and seed, scored on the fold's unseen trials.

    Every cell goes to the sweep file as it finishes: Ctrl-C keeps them, a rerun reuses them, a failing cell records its error and the others go on. The best setting is chosen on the validation folds only.
    """
    from ..core.errors import MocapDmpError
    from ..services.sweep import sweep
    from ..services.sweep.engines import make_engine
    from ..services.sweep.report import summarise
    from ..services.sweep.spec import parse_grid, parse_metrics, parse_seeds
    from .sweep_view import show_sweep

    try:  # what the options say, checked before the data is read: a mistake there is a usage error
        parse_grid(grid or ())
        parse_metrics(metric or ())
        parse_seeds(seeds)
        make_engine(engine, workers=workers, address=address)
    except MocapDmpError as exc:
        raise typer.BadParameter(exc.message) from None

    with SweepBar(enabled=True) as bar:
        result = sweep(
            data, out_path, folds=folds, grid=grid or (), metrics=metric or (), seeds=seeds, overrides=overrides or (),
            validate=validate, engine=engine, workers=workers, address=address, force=force, progress=bar,
        )  # fmt: skip
    from ..services.sweep.report import sweep_file_summary

    cells = result.cells
    summary = sweep_file_summary(result.path)
    if not json_out:
        out.print(f"{len(cells.rows)} cells: {cells.reused} reused, {cells.ran} ran ({cells.failed} failed) in "
                  f"{cells.seconds:.1f} s; wrote {result.path}", markup=False)  # fmt: skip
    show_sweep(summary, json_out=json_out, cells=False)
    if cells.failed:
        raise fail(f"{cells.failed} of {cells.ran} cells failed (their errors are in {result.path}: mocapdmp info "
                   f"{result.path}); the others are there too; a rerun runs the failed ones again")  # fmt: skip
